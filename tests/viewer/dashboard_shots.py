"""natmo's dashboards in Rerun's web viewer: a recording of each scene kind, opened with its
committed dashboard, screenshotted in headless Chromium, and every view it shows checked for
data. The opt-in viewer test (NATMO_VIEWER_TEST=1 in tests/it/viz_python.rs); run it through
scripts/dashboard-shots.sh, which finds or installs what it needs.

Usage: dashboard_shots.py --natmo BIN --rerun RERUN --chromium EXE --node-modules DIR
       --out DIR [--dashboards DIR] [KIND ...]

For each kind (default: every dashboards/*.json):
1. natmo records a scene of that kind (its application is natmo-{kind});
2. the recording's own blueprint is dropped (Rerun's reader rewrites its recording store
   alone), so that the layout on screen can only come from dashboards/{kind}.rbl;
3. `rerun --serve-web` serves it with dashboards/{kind}.rbl on loopback, and so an empty
   recording of the same application with the same .rbl (the layout without data);
4. tests/viewer/shot.js screenshots both (OUT/{kind}.png, OUT/{kind}-empty.png);
5. every view on screen (the first tab of each tab container), located from
   dashboards/{kind}.json's tree and shares, must differ from the empty layout's in at least
   MIN_CHANGED of its pixels: the view shows data.

Prints one line per view and per problem, and writes the same to OUT/report.txt.
Exit 0 when every view shows data."""

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from PIL import Image, ImageChops
from rerun.experimental import LazyChunkStream, RrdReader

ROOT = Path(__file__).resolve().parents[2]
WIDTH, HEIGHT = 1400, 900
# The viewer's chrome at that size, in pixels (measured on Rerun 0.36.3's web viewer with the
# side panels collapsed): the top bar, the expanded time panel at the bottom, a tab bar.
TOP, TIME_PANEL, TAB_BAR = 29, 152, 24
# A view shows data when this share of its pixels (its inner 84 %) differs from the empty
# layout's by more than PIXEL_DELTA in some channel.
MIN_CHANGED, PIXEL_DELTA, INSET = 0.002, 40, 0.08

BALLS_3D = """# A 3-D sphere world for the viewer test (written by tests/viewer/dashboard_shots.py).
name = "balls3d"
dim = 3
destination = [4.0, 0.0, 0.0]

[workspace]
shape = "ball"
center = [0.0, 0.0, 0.0]
radius = 6.0

[[obstacles]]
name = "north"
shape = "ball"
center = [0.0, 2.5, 0.0]
radius = 1.5

[[obstacles]]
name = "low"
shape = "ball"
center = [-2.0, -2.0, -1.0]
radius = 1.0
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Natmo:
    def __init__(self, binary: str, out: Path):
        self.binary, self.out = binary, out
        self.env = {**os.environ, "NATMO_CACHE_DIR": str(ROOT / "target/test-cache"), "RERUN_ANALYTICS": "off"}

    def run(self, *args: str, timeout: float = 900) -> None:
        p = subprocess.run([self.binary, *args], cwd=ROOT, env=self.env, capture_output=True, text=True,
                           timeout=timeout)
        # Exit 1 means a run missed its goal: the recording is still written.
        if p.returncode not in (0, 1):
            raise RuntimeError(f"natmo {' '.join(args)}: exit {p.returncode}: {p.stderr.strip()[-2000:]}")

    def record(self, kind: str) -> Path:
        rrd = self.out / f"{kind}-recorded.rrd"
        save = ["--rerun", f"save={rrd}"]
        if kind == "world":
            self.run("sim", "worlds/me570.toml", "--starts", "4", *save)
        elif kind == "world_3d":
            world = self.out / "balls3d.toml"
            world.write_text(BALLS_3D)
            self.run("sim", str(world), "--starts", "3", *save)
        elif kind == "star_world":
            self.run("sim", "worlds/star_boxes.toml", "--starts", "4", *save)
        elif kind == "star_world_3d":
            self.run("sim", "worlds/spatial.toml", "--starts", "2", *save)
        elif kind == "arm":
            self.run("arm-sim", "robots/rr.urdf", *save)
        elif kind == "cspace":
            self.run("cspace", "robots/rr.urdf", "--obstacles", "robots/rr.cspace.toml", "--goal", "0,1.5",
                     "--starts", "2", *save)
        elif kind == "cspace_3d":
            self.run("cspace", "robots/planar3.urdf", "--obstacles", "robots/planar3.cspace.toml", "--goal",
                     "1.6,0,0", "--starts", "1", *save)
        elif kind == "satellite":
            self.run("attitude", "census", "--samples", "60", *save)
        elif kind == "service":
            self.service(rrd)
        elif kind == "demo":
            self.run("demo", "--starts", "2", *save, timeout=1500)
        else:
            raise RuntimeError(f"no recipe for the dashboard {kind}")
        if not rrd.exists():
            raise RuntimeError(f"{kind}: natmo wrote no {rrd}")
        return rrd

    def service(self, rrd: Path) -> None:
        """natmo serve with a recording, one named Python client through me570, then SIGTERM
        (which flushes the recording)."""
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        log = open(self.out / "service-serve.log", "w")
        serve = subprocess.Popen([self.binary, "serve", "--listen", endpoint, "--worlds", "worlds/me570.toml",
                                  "--rerun", f"save={rrd}"], cwd=ROOT, env=self.env, stdout=log,
                                 stderr=subprocess.STDOUT, start_new_session=True)
        try:
            t0 = time.time()
            while "natmo: serving on" not in (self.out / "service-serve.log").read_text():
                if serve.poll() is not None or time.time() - t0 > 600:
                    raise RuntimeError(f"natmo serve did not start: {(self.out / 'service-serve.log').read_text()}")
                time.sleep(0.2)
            # The client package from the tree when the venv lacks it (test-all.sh installs it).
            path = os.pathsep.join(filter(None, [str(ROOT / "clients/python/src"), self.env.get("PYTHONPATH")]))
            client = subprocess.run([sys.executable, "examples/python/point_robot.py", "--connect", endpoint,
                                     "--world", "me570", "--name", "viewer-test", "--json"], cwd=ROOT,
                                    env={**self.env, "PYTHONPATH": path}, capture_output=True, text=True,
                                    timeout=300)
            if client.returncode != 0:
                raise RuntimeError(f"point_robot.py: exit {client.returncode}: {client.stderr.strip()[-2000:]}")
            time.sleep(1.0)
        finally:
            serve.send_signal(signal.SIGTERM)
            try:
                serve.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(serve.pid, signal.SIGKILL)
                serve.wait()
            log.close()


def data_only(rrd: Path, out: Path) -> str:
    """The recording store of `rrd` alone into `out` (no blueprint); returns its application."""
    r = RrdReader(rrd)
    (rec,) = r.recordings()
    r.stream(store=rec).write_rrd(out, application_id=rec.application_id, recording_id=rec.recording_id)
    return rec.application_id


def serve(rerun: str, files: list[Path], log: Path) -> tuple[subprocess.Popen, str]:
    web, grpc = free_port(), free_port()
    p = subprocess.Popen([rerun, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web), "--port",
                          str(grpc), *map(str, files)], env={**os.environ, "RERUN_ANALYTICS": "off"},
                         stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"
    t0 = time.time()
    while True:
        try:
            socket.create_connection(("127.0.0.1", web), timeout=1).close()
            return p, url
        except OSError:
            if p.poll() is not None or time.time() - t0 > 60:
                raise RuntimeError(f"rerun --serve-web did not start: {log.read_text()}")
            time.sleep(0.3)


def stop(p: subprocess.Popen) -> None:
    """Stop a server started here, and its children (the pip `rerun` runs the viewer as one)."""
    try:
        os.killpg(p.pid, signal.SIGTERM)
        p.wait(timeout=20)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait()


def visible_views(node: dict, box: tuple[float, float, float, float], in_tabs: bool = False) -> list:
    """(view name, class, box) of every view on screen in `box` (x0, y0, x1, y1): a tab
    container shows its first tab under its tab bar; a view outside one sits under a tab bar
    of its own."""
    ((tag, n),) = node.items()
    x0, y0, x1, y1 = box
    if tag == "view":
        return [(n["name"], n["class"], (x0, y0 if in_tabs else y0 + TAB_BAR, x1, y1))]
    if tag == "tabs":
        return visible_views(n["items"][0], (x0, y0 + TAB_BAR, x1, y1), in_tabs=True)
    shares = n["shares"] or [1.0] * len(n["items"])
    total, at, out = sum(shares), 0.0, []
    for item, s in zip(n["items"], shares):
        if tag == "horizontal":
            part = (x0 + (x1 - x0) * at / total, y0, x0 + (x1 - x0) * (at + s) / total, y1)
        else:
            part = (x0, y0 + (y1 - y0) * at / total, x1, y0 + (y1 - y0) * (at + s) / total)
        out += visible_views(item, part)
        at += s
    return out


def changed(shot: Image.Image, empty: Image.Image, box: tuple) -> float:
    """The share of the pixels of `box` (less an inset) that differ between the two shots."""
    x0, y0, x1, y1 = box
    dx, dy = (x1 - x0) * INSET, (y1 - y0) * INSET
    crop = tuple(round(v) for v in (x0 + dx, y0 + dy, x1 - dx, y1 - dy))
    diff = ImageChops.difference(shot.crop(crop), empty.crop(crop)).convert("RGB")
    # The largest channel difference of each pixel, thresholded.
    mx = ImageChops.lighter(ImageChops.lighter(*diff.split()[:2]), diff.split()[2])
    hist = mx.histogram()
    return sum(hist[PIXEL_DELTA + 1:]) / max(1, sum(hist))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--natmo", required=True)
    ap.add_argument("--rerun", required=True)
    ap.add_argument("--chromium", required=True)
    ap.add_argument("--node-modules", required=True)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--dashboards", type=Path, default=ROOT / "dashboards",
                    help="the folder of the .rbl and .json files (default: the committed ones)")
    ap.add_argument("--min-ms", type=int, default=12000, help="time each page gets before the first shot")
    ap.add_argument("--max-ms", type=int, default=60000, help="time after which a changing page is shot")
    ap.add_argument("kinds", nargs="*")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    kinds = a.kinds or sorted(p.stem for p in a.dashboards.glob("*.json"))
    natmo = Natmo(a.natmo, a.out)
    lines, problems = [], []

    def say(s: str) -> None:
        print(s, flush=True)
        lines.append(s)

    for kind in kinds:
        t0 = time.time()
        layout = json.loads((a.dashboards / f"{kind}.json").read_text())["layout"]
        rbl = a.dashboards / f"{kind}.rbl"
        try:
            recorded = natmo.record(kind)
            data = a.out / f"{kind}.rrd"
            app = data_only(recorded, data)
            if app != f"natmo-{kind}":
                problems.append(f"{kind}: the recording's application is {app}, not natmo-{kind}")
            empty = a.out / f"{kind}-empty.rrd"
            LazyChunkStream.from_iter([]).write_rrd(empty, application_id=app, recording_id="empty")
            shots = []
            for name, rrd in [(kind, data), (f"{kind}-empty", empty)]:
                p, url = serve(a.rerun, [rrd, rbl], a.out / f"{name}-rerun.log")
                try:
                    png = a.out / f"{name}.png"
                    subprocess.run(["node", str(ROOT / "tests/viewer/shot.js"), a.chromium, f"{WIDTH}x{HEIGHT}",
                                    str(a.min_ms), str(a.max_ms), url, str(png)], check=True, timeout=900,
                                   env={**os.environ, "NODE_PATH": a.node_modules})
                    shots.append(Image.open(png).convert("RGB"))
                finally:
                    stop(p)
        except (RuntimeError, subprocess.SubprocessError, OSError, ValueError) as e:
            problems.append(f"{kind}: {e}")
            continue
        views = visible_views(layout, (0, TOP, WIDTH, HEIGHT - TIME_PANEL))
        for name, cls, box in views:
            share = changed(shots[0], shots[1], box)
            ok = share >= MIN_CHANGED
            say(f"{kind}: {cls} view {name!r}: {100 * share:.2f} % of its pixels differ from the empty layout's")
            if not ok:
                problems.append(f"{kind}: the {cls} view {name!r} shows no data")
        say(f"{kind}: {len(views)} views on screen, {time.time() - t0:.0f} s")
    for p in problems:
        say(f"problem: {p}")
    say(f"{len(kinds)} dashboards, {len(problems)} problems")
    (a.out / "report.txt").write_text("\n".join(lines) + "\n")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
