"""Read the committed dashboards back with Rerun's own tools (rerun-sdk==0.36.3) and check
that each applies as described. Usage: check_rbl.py RERUN DASHBOARDS_DIR

For every DIR/{kind}.json (the layout `natmo dashboards` describes) and DIR/{kind}.rbl beside
it: the .rbl holds one blueprint store, of application natmo-{kind}, and nothing else (no
recording store: `rerun rrd print` lists every store info, an empty one too); its viewport's
tree of containers and views is the .json's, node for node (container kinds, names and
shares; view classes, names, origins and content queries); every container has a name.
Prints one line per problem and a count per dashboard. Exit 0 when all hold."""

import json
import os
import re
import subprocess
import sys
import uuid
from pathlib import Path

from rerun.experimental import RrdReader

# ContainerBlueprint:container_kind (rerun.blueprint.components.ContainerKind).
KINDS = {1: "tabs", 2: "horizontal", 3: "vertical", 4: "grid"}
# ViewBlueprint:class_identifier by the .json's view class.
CLASSES = {"spatial3d": "3D", "spatial2d": "2D", "time_series": "TimeSeries", "text": "TextDocument"}


def rows(path: Path, store) -> dict[str, dict]:
    """The blueprint's entities and their last values (each is logged once)."""
    out: dict[str, dict] = {}
    for ch in RrdReader(path).stream(store=store):
        rb = ch.to_record_batch()
        d = rb.select([n for n in rb.schema.names if ":" in n]).to_pydict()
        row = out.setdefault(ch.entity_path, {})
        for k, v in d.items():
            if v and v[-1] is not None:
                row[k] = v[-1]
    return out


def compare(kind: str, want: dict, path: str, bp: dict, problems: list) -> int:
    """Compare the .json node `want` with the blueprint entity at `path`; returns the
    number of nodes compared."""
    row = bp.get(path)
    if row is None:
        problems.append(f"{kind}: {path} is missing")
        return 0
    ((tag, node),) = want.items()
    if tag == "view":
        got = {
            "class": (row.get("ViewBlueprint:class_identifier") or [None])[0],
            "name": (row.get("ViewBlueprint:display_name") or [None])[0],
            "origin": (row.get("ViewBlueprint:space_origin") or [None])[0],
            "contents": bp.get(f"{path}/ViewContents", {}).get("ViewContents:query"),
        }
        expect = {
            "class": CLASSES[node["class"]],
            "name": node["name"],
            "origin": node["origin"],
            "contents": node["contents"] or ["$origin/**"],
        }
        for k in expect:
            if got[k] != expect[k]:
                problems.append(f"{kind}: view {node['name']!r}: {k} {got[k]!r}, not {expect[k]!r}")
        return 1
    got_kind = KINDS.get((row.get("ContainerBlueprint:container_kind") or [None])[0])
    name = (row.get("ContainerBlueprint:display_name") or [None])[0]
    if got_kind != tag:
        problems.append(f"{kind}: container {node['name']!r} is {got_kind}, not {tag}")
    if not name:
        problems.append(f"{kind}: container {path} has no name (want {node['name']!r})")
    elif name != node["name"]:
        problems.append(f"{kind}: container named {name!r}, not {node['name']!r}")
    shares = row.get("ContainerBlueprint:col_shares" if tag == "horizontal" else "ContainerBlueprint:row_shares")
    if tag != "tabs" and node["shares"] and shares != node["shares"]:
        problems.append(f"{kind}: container {node['name']!r}: shares {shares}, not {node['shares']}")
    kids = row.get("ContainerBlueprint:contents") or []
    if len(kids) != len(node["items"]):
        problems.append(f"{kind}: container {node['name']!r}: {len(kids)} items, not {len(node['items'])}")
    return 1 + sum(compare(kind, w, p, bp, problems) for w, p in zip(node["items"], kids))


def main(rerun: str, folder: str) -> int:
    problems: list[str] = []
    files = sorted(Path(folder).glob("*.json"))
    if not files:
        problems.append(f"{folder}: no dashboards")
    for js in files:
        kind = js.stem
        rbl = js.with_suffix(".rbl")
        want = json.loads(js.read_text())
        printed = subprocess.run(
            [rerun, "rrd", "print", str(rbl)], capture_output=True, text=True, env={**os.environ, "RERUN_ANALYTICS": "off"}
        )
        if printed.returncode != 0:
            problems.append(f"{rbl}: rerun rrd print: {printed.stderr.strip()}")
            continue
        infos = re.findall(r"StoreInfo \{\s*store_id: StoreId\(\s*(\w+),\s*\"([^\"]*)\"", printed.stdout)
        if infos != [("Blueprint", f"natmo-{kind}")]:
            problems.append(f"{rbl}: store infos {infos}, not the one of a blueprint of natmo-{kind}")
        r = RrdReader(rbl)
        if r.recordings():
            problems.append(f"{rbl}: holds a recording")
        bps = r.blueprints()
        if len(bps) != 1:
            problems.append(f"{rbl}: {len(bps)} blueprints")
            continue
        bp = rows(rbl, bps[0])
        stray = [e for e in bp if not re.match(r"/(container|view)/|/(viewport|time_panel|blueprint_panel|selection_panel)$", e)]
        if stray:
            problems.append(f"{rbl}: entities that are not the blueprint's: {stray}")
        root = (bp.get("/viewport", {}).get("ViewportBlueprint:root_container") or [None])[0]
        if root is None:
            problems.append(f"{rbl}: no root container")
            continue
        n = compare(kind, want["layout"], f"/container/{uuid.UUID(bytes=bytes(root))}", bp, problems)
        timeline = (bp.get("/time_panel", {}).get("TimePanelBlueprint:timeline") or [None])[0]
        if timeline != want["timeline"]:
            problems.append(f"{rbl}: time panel on {timeline!r}, not {want['timeline']!r}")
        print(f"{kind}: {n} nodes")
    for p in problems:
        print("problem:", p)
    print(f"{len(files)} dashboards, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
