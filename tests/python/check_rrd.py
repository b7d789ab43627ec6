"""Read a `natmo demo` recording back with Rerun's own reader (rerun-sdk==0.36.3) and check
that every scene is there with sensible values. Usage: check_rrd.py DEMO.rrd

Checks: one recording; each bundled scene's entities (a planar world's in 2-D archetypes,
a 3-D world's in 3-D ones); every point-robot run's path ends at its world's destination; φ stays in [0, 1]; the satellite's attitude quaternions are unit;
the service logged its clients and its query rate. Exit 0 when all hold."""

import math
import sys
from collections import defaultdict

from rerun.experimental import RrdReader


def main(path: str) -> int:
    r = RrdReader(path)
    recs = r.recordings()
    assert len(recs) == 1, recs
    rows: dict[str, list[dict]] = defaultdict(list)
    for ch in r.stream():
        rb = ch.to_record_batch()
        # Only the data columns: timestamps in nanoseconds do not convert without pandas.
        keep = [n for n in rb.schema.names if ":" in n]
        d = rb.select(keep).to_pydict()
        n = len(next(iter(d.values()))) if d else 0
        for i in range(n):
            rows[ch.entity_path].append({k: v[i] for k, v in d.items()})
    entities = set(rows)

    def values(entity: str, column: str) -> list:
        return [x[column] for x in rows[entity] if x.get(column) is not None]

    problems = []
    # Planar worlds in 2-D archetypes (for the dashboards' top-down 2-D views), 3-D in 3-D.
    worlds = {"me570": 2, "star_boxes": 2, "spatial": 3}
    for w, dim in worlds.items():
        for need in ["world/destination", "world/critical_points", "world/report"]:
            if f"/{w}/{need}" not in entities:
                problems.append(f"{w}: no {need}")
        dest = values(f"/{w}/world/destination", f"Points{dim}D:positions")[0][0]
        paths = sorted(e for e in entities if e.startswith(f"/{w}/runs/") and e.endswith("/path"))
        if not paths:
            problems.append(f"{w}: no runs")
        for e in paths:
            strip = values(e, f"LineStrips{dim}D:strips")[0][0]
            end = strip[-1]
            gap = math.dist(end, dest)
            if gap > 2e-3:
                problems.append(f"{e}: ends {gap:.2e} from the destination {dest}")
        for e in (e for e in entities if e.startswith(f"/{w}/plots/phi/run")):
            phis = [v[0] for v in values(e, "Scalars:scalars")]
            if not phis or min(phis) < 0.0 or max(phis) > 1.0:
                problems.append(f"{e}: φ outside [0, 1]: {min(phis)}..{max(phis)}")
    if "/star_boxes/model/destination" not in entities:
        problems.append("star_boxes: no model sphere world")
    for a in ["rr", "planar3", "scara"]:
        for need in ["arm/target", "arm/ee_path"]:
            if f"/{a}/{need}" not in entities:
                problems.append(f"{a}: no {need}")
    quats = values("/lee2010/satellite/body", "Transform3D:quaternion")
    if len(quats) < 100:
        problems.append(f"satellite: {len(quats)} attitudes")
    for q in quats:
        n = math.sqrt(sum(c * c for c in q[0]))
        if abs(n - 1.0) > 1e-5:
            problems.append(f"satellite: a quaternion of norm {n}")
            break
    clients = [e for e in entities if e.startswith("/clients/") and e.endswith("/robot")]
    if len(clients) < 3:
        problems.append(f"service: {len(clients)} clients drawn")
    if not values("/service/rate/nav", "Scalars:scalars"):
        problems.append("service: no nav rate")
    for p in problems:
        print("problem:", p)
    print(f"{len(entities)} entities, {sum(len(v) for v in rows.values())} rows, "
          f"{len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
