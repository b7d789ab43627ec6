"""Print, as one JSON line, every client drawn in a `natmo serve --rerun save=...` recording:
{"/clients/{client}/{world}": {"last": [x, y, z], "path_points": n}}.
Usage: client_tracks.py SERVE.rrd"""

import json
import sys
from collections import defaultdict

from rerun.experimental import RrdReader


def main(path: str) -> int:
    last: dict[str, list] = {}
    points: dict[str, int] = defaultdict(int)
    for ch in RrdReader(path).stream():
        e = ch.entity_path
        if not e.startswith("/clients/"):
            continue
        rb = ch.to_record_batch()
        d = rb.select([n for n in rb.schema.names if ":" in n]).to_pydict()
        if e.endswith("/robot"):
            for v in d.get("Points3D:positions", []):
                if v:
                    last[e.removesuffix("/robot")] = v[-1]
        elif e.endswith("/path"):
            for v in d.get("LineStrips3D:strips", []):
                if v:
                    key = e.removesuffix("/path")
                    points[key] = max(points[key], len(v[-1]))
    print(json.dumps({k: {"last": last[k], "path_points": points.get(k, 0)} for k in last}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
