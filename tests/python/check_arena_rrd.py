"""Read a `natmo arena --rerun` recording back with Rerun's own reader (rerun-sdk==0.36.3)
and check it against the arena's results.csv. Usage: check_arena_rrd.py ARENA.rrd RESULTS.csv

Checks, for every (world, planner, trial) row of the CSV: the entity
/arena/{world}/{planner}/trial_{i} holds one line strip (2-D or 3-D, as the world), its label
says solved exactly when the row does, and the strips of one trial start at the same point
for every planner (the same start), which is one of /arena/{world}/starts; a solved trial
ends within 2 % of the world's size of /arena/{world}/world/destination; no trial entity
exists without a row. Prints one line per problem and a count per world and planner.
Exit 0 when all hold."""

import csv
import math
import sys
from collections import defaultdict

from rerun.experimental import RrdReader


def entity(s: str) -> str:
    return "".join(c if c.isascii() and (c.isalnum() or c in "_-") else "_" for c in s)


def main(rrd: str, results: str) -> int:
    r = RrdReader(rrd)
    rows: dict[str, list[dict]] = defaultdict(list)
    for ch in r.stream():
        rb = ch.to_record_batch()
        keep = [n for n in rb.schema.names if ":" in n]
        d = rb.select(keep).to_pydict()
        n = len(next(iter(d.values()))) if d else 0
        for i in range(n):
            rows[ch.entity_path].append({k: v[i] for k, v in d.items()})

    def value(e: str, suffix: str):
        for x in rows.get(e, []):
            for k, v in x.items():
                if k.endswith(suffix) and v is not None:
                    return k, v
        return None, None

    problems = []
    with open(results) as f:
        table = list(csv.DictReader(f))
    counts: dict[tuple[str, str], int] = defaultdict(int)
    first: dict[tuple[str, str], list[float]] = {}
    seen = set()
    for t in table:
        w, p, i = entity(t["world"]), entity(t["planner"]), t["trial"]
        e = f"/arena/{w}/{p}/trial_{i}"
        seen.add(e)
        kind, strips = value(e, ":strips")
        if strips is None:
            if int(t["waypoints"]) >= 2 or t["exec_reached"] == "true":
                problems.append(f"{e}: no line strip")
            continue
        if len(strips) != 1 or len(strips[0]) < 2:
            problems.append(f"{e}: {len(strips)} strips")
            continue
        counts[(t["world"], t["planner"])] += 1
        strip = strips[0]
        _, labels = value(e, ":labels")
        label = labels[0] if labels else ""
        solved = t["solved"] == "true"
        if solved != label.endswith(", solved"):
            problems.append(f"{e}: label {label!r} but solved = {t['solved']}")
        start = strip[0]
        key = (w, i)
        if key in first:
            if math.dist(first[key], start) > 1e-5:
                problems.append(f"{e}: starts at {start}, another planner at {first[key]}")
        else:
            first[key] = start
        _, starts = value(f"/arena/{w}/starts", ":positions")
        if not starts or min(math.dist(start, s) for s in starts) > 1e-5:
            problems.append(f"{e}: its start {start} is not among /arena/{w}/starts")
        _, dest = value(f"/arena/{w}/world/destination", ":positions")
        env = [pt for k in rows if k.startswith(f"/arena/{w}/world/workspace/")
               for x in rows[k] for kk, v in x.items() if kk.endswith(":strips") and v
               for s in v for pt in s]
        if solved and dest and env:
            size = max(max(c) - min(c) for c in zip(*env))
            gap = math.dist(strip[-1], dest[0])
            if gap > 0.02 * size:
                problems.append(f"{e}: solved but ends {gap:.3g} from the destination")
        if (kind.startswith("LineStrips2D") and len(start) != 2) or (
            kind.startswith("LineStrips3D") and len(start) != 3
        ):
            problems.append(f"{e}: {kind} with {len(start)}-D points")
    extra = [e for e in rows if e.count("/") == 4 and "/trial_" in e and e not in seen]
    for e in extra:
        problems.append(f"{e}: no row in the CSV")
    for (w, p), n in sorted(counts.items()):
        print(f"{w} {p}: {n} trials")
    for p in problems:
        print("problem:", p)
    print(f"{len(rows)} entities, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
