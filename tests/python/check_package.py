#!/usr/bin/env python3
"""Check the client package as installed: that it is the one in ``clients/python``, its
metadata (``eclipse-zenoh`` the only requirement), its defaults against natmo's, the protocol
check against a real ``natmo serve``, and the retry of ``no_reply``: against a ``natmo
router`` with nothing behind it, then with a ``natmo serve`` started behind the router while
the client is already asking. Run by tests/it/bus_python.rs:

    python tests/python/check_package.py --connect tcp/127.0.0.1:7447 \\
        --router tcp/127.0.0.1:7448 --natmo target/release/natmo

Prints one line per check on stderr and a JSON summary on stdout; exits 0 when every check
passes, 1 otherwise. Installs nothing.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import inspect
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any, Callable, Sequence

import natmo_client
import natmo_client.client
from natmo_client import PROTOCOL, Info, Natmo, NatmoError, check_protocol

REPO = Path(__file__).resolve().parents[2]
SOURCE = REPO / "clients" / "python" / "src" / "natmo_client"

FAILURES: list[str] = []
PASSED: list[str] = []
NOTES: list[str] = []


def expect(cond: bool, what: str) -> None:
    if not cond:
        raise AssertionError(what)


def raises(kind: str, f: Callable[[], Any]) -> NatmoError:
    """``f()`` must raise a :class:`NatmoError` of this kind with a one-line message."""
    try:
        got = f()
    except NatmoError as e:
        expect(e.kind == kind, f"expected kind {kind}, got {e.kind}: {e.message}")
        expect(bool(e.message) and "\n" not in e.message, f"one-line message: {e.message!r}")
        return e
    raise AssertionError(f"expected NatmoError({kind}), got {got!r}")


def check(name: str):
    """Run the decorated function as one named check, recording the outcome."""
    def run(f: Callable[[], None]) -> Callable[[], None]:
        t0 = time.perf_counter()
        try:
            f()
        except Exception as e:  # noqa: BLE001 - every failure is reported
            FAILURES.append(f"{name}: {e}")
            print(f"FAIL {name}: {e}", file=sys.stderr)
            traceback.print_exc(file=sys.stderr)
        else:
            PASSED.append(name)
            print(f"ok   {name} ({1e3 * (time.perf_counter() - t0):.1f} ms)", file=sys.stderr)
        return f
    return run


def natmo_help(natmo: str, *command: str) -> str:
    out = subprocess.run([natmo, *command, "--help"], capture_output=True, text=True,
                         timeout=30, check=True)
    return out.stdout


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", required=True, help="a running natmo serve")
    ap.add_argument("--router", required=True, help="a natmo router with nothing behind it")
    ap.add_argument("--natmo", required=True, help="the natmo binary")
    ap.add_argument("--cache", help="NATMO_CACHE_DIR for the natmo serve started here")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()

    @check("the package imported is the one installed from clients/python")
    def _() -> None:
        here = Path(natmo_client.__file__).resolve().parent
        dist = importlib.metadata.distribution("natmo-client")
        expect(dist.version == natmo_client.__version__,
               f"version {dist.version} vs {natmo_client.__version__}")
        files = {Path(str(f)).name for f in dist.files or [] if str(f).startswith("natmo_client/")}
        expect("py.typed" in files and (here / "py.typed").is_file(), "py.typed is installed")
        if here == SOURCE.resolve():
            NOTES.append("natmo_client is an editable install (imported from clients/python)")
        stale = [p.name for p in sorted(SOURCE.glob("*.py"))
                 if not (here / p.name).is_file()
                 or (here / p.name).read_bytes() != p.read_bytes()]
        expect(not stale, f"installed files differ from clients/python: {stale} (reinstall: "
                          f"pip install ./clients/python, or run ./scripts/test-all.sh)")

    @check("metadata: eclipse-zenoh is the only requirement, numpy an extra")
    def _() -> None:
        md = importlib.metadata.metadata("natmo-client")
        expect(md["Name"] == "natmo-client", f"name {md['Name']}")
        reqs = importlib.metadata.requires("natmo-client") or []
        plain = [r for r in reqs if "extra ==" not in r]
        expect(len(plain) == 1 and plain[0].replace(" ", "").startswith("eclipse-zenoh"),
               f"requirements {plain}")
        expect(any(r.startswith("numpy") and 'extra == "numpy"' in r for r in reqs),
               f"the numpy extra: {reqs}")
        out = subprocess.run([sys.executable, "-c", "import sys, natmo_client; "
                              "print('numpy' in sys.modules)"],
                             capture_output=True, text=True, timeout=60, check=True)
        expect(out.stdout.strip() == "False", "importing natmo_client imports no numpy")
        expect(md["Requires-Python"] is not None, "Requires-Python")

    @check("defaults are natmo's: endpoint, timeout, no request field of its own")
    def _() -> None:
        serve = natmo_help(args.natmo, "serve")
        expect(natmo_client.DEFAULT_ENDPOINT in serve,
               f"{natmo_client.DEFAULT_ENDPOINT} in natmo serve --help")
        query = natmo_help(args.natmo, "query")
        m = re.search(r"--timeout[^\n]*(?:\n(?!\s*-)[^\n]*)*?\[default: ([0-9.]+)\]", query)
        expect(m is not None, f"natmo query --help shows the --timeout default:\n{query}")
        expect(float(m.group(1)) == natmo_client.DEFAULT_TIMEOUT,
               f"natmo query --timeout {m.group(1)} vs {natmo_client.DEFAULT_TIMEOUT}")
        sig = inspect.signature(Natmo)
        expect(sig.parameters["timeout"].default == natmo_client.DEFAULT_TIMEOUT, "timeout")
        expect(sig.parameters["endpoint"].default == natmo_client.DEFAULT_ENDPOINT, "endpoint")
        # Left out, a field is not sent: the service's default applies.
        expect(Natmo.nav_request([1, 2]) == {"q": [1.0, 2.0]}, "nav sends q alone")
        expect(Natmo.arm_request([0.1], target=[1, 0, 0]) == {"q": [0.1], "target": [1.0, 0.0, 0.0]},
               "arm sends q and target alone (no gravity: the service's default is off)")
        expect(inspect.signature(Natmo.arm).parameters["gravity"].default is False,
               "gravity defaults to False")
        expect(Natmo.attitude_request(omega=[0, 0, 1], quat=[1, 0, 0, 0])
               == {"omega": [0.0, 0.0, 1.0], "quat": [1.0, 0.0, 0.0, 0.0]},
               "attitude sends omega and the attitude alone")
        expect(inspect.signature(Natmo.attitude).parameters["omega"].default
               is inspect.Parameter.empty, "omega is required, as in the service")

    @check("check_protocol: equal numbers pass, others and none are refused")
    def _() -> None:
        expect(PROTOCOL == 1, f"PROTOCOL {PROTOCOL}")
        expect(check_protocol(1) == 1, "1 against 1")
        expect(check_protocol(3, supported=3) == 3, "3 against 3")
        e = raises("incompatible", lambda: check_protocol(2))
        expect("protocol 2" in e.message and "upgrade natmo-client" in e.message, e.message)
        e = raises("incompatible", lambda: check_protocol(1, supported=2))
        expect("protocol 1" in e.message and "upgrade natmo" in e.message, e.message)
        raises("incompatible", lambda: check_protocol(0))
        e = raises("incompatible", lambda: check_protocol(None))
        expect("no protocol" in e.message, e.message)
        for bad in ("1", 1.0, True, [1]):
            raises("protocol", lambda bad=bad: check_protocol(bad))

    @check("the real natmo/info carries protocol 1; the client checks it on opening")
    def _() -> None:
        with Natmo(args.connect) as bus:
            expect(isinstance(bus.service, Info), f"service {bus.service!r}")
            expect(bus.service.protocol == PROTOCOL == 1, f"protocol {bus.service.protocol}")
            expect(bus.queries == 1, f"one query on opening, got {bus.queries}")
            # The same number read by natmo's own command line.
            out = subprocess.run([args.natmo, "query", "natmo/info", "--connect", args.connect],
                                 capture_output=True, text=True, timeout=30, check=True)
            expect(json.loads(out.stdout)["protocol"] == 1, f"natmo query: {out.stdout}")
            # The real reply against a client of another number: refused.
            raises("incompatible", lambda: check_protocol(bus.service.protocol, supported=2))
        with Natmo(args.connect, check_protocol=False) as bus:
            expect(bus.service is None and bus.queries == 0, "check_protocol=False asks nothing")
            expect(bus.check_protocol().protocol == 1, "check_protocol() later")
        # A client written for protocol 2 refuses this service when it opens.
        saved = natmo_client.client.PROTOCOL
        natmo_client.client.PROTOCOL = 2
        try:
            e = raises("incompatible", lambda: Natmo(args.connect))
            expect("the service speaks protocol 1, this client protocol 2" in e.message,
                   e.message)
        finally:
            natmo_client.client.PROTOCOL = saved

    @check("retry: a key nothing serves is asked 1 + retries times, then no_reply")
    def _() -> None:
        with Natmo(args.router, check_protocol=False, retries=0) as bus:
            t0 = time.perf_counter()
            e = raises("no_reply", bus.info)
            once = time.perf_counter() - t0
            expect(bus.queries == 1 and bus.retried == 0,
                   f"retries=0: {bus.queries} queries, {bus.retried} retried")
            expect("1 query" in e.message, e.message)
        with Natmo(args.router, check_protocol=False, retries=3, retry_delay=0.05) as bus:
            t0 = time.perf_counter()
            e = raises("no_reply", bus.info)
            elapsed = time.perf_counter() - t0
            expect(bus.queries == 4 and bus.retried == 3,
                   f"retries=3: {bus.queries} queries, {bus.retried} retried")
            expect("4 queries" in e.message, e.message)
            # 0.05 + 0.1 + 0.2 s of waiting, and not much more.
            expect(0.35 <= elapsed < 0.35 + 4 * once + 2.0, f"elapsed {elapsed:.3f} s")
            NOTES.append(f"no_reply through a router: {1e3 * once:.1f} ms for one query, "
                         f"{elapsed:.3f} s with 3 retries of 0.05 s doubling")
        # Opening checks the protocol: with no service, that is a no_reply after the retries.
        raises("no_reply", lambda: Natmo(args.router, retries=1, retry_delay=0.01))

    @check("retry: not for a timeout (the service is still working)")
    def _() -> None:
        with Natmo(args.connect, timeout=0.2) as bus:
            before = bus.queries
            # A goal override is tuned and certified on first use: OMPL's 70 circles take
            # seconds (about 19 s when measured), not 0.2 s. (me570 no longer does: it is
            # proved in a tenth of a second.)
            raises("timeout", lambda: bus.nav("ompl_circles", [58.0, 34.0], goal=[59.0, 35.5]))
            expect(bus.queries - before == 1 and bus.retried == 0,
                   f"{bus.queries - before} queries, {bus.retried} retried")

    @check("retry: a client that asks before the service is up gets it once it serves")
    def _() -> None:
        log = tempfile.NamedTemporaryFile("w+", prefix="natmo-late-serve-", suffix=".log",
                                          delete=False)
        env = dict(os.environ)
        if args.cache:
            env["NATMO_CACHE_DIR"] = args.cache
        serve = subprocess.Popen(
            [args.natmo, "serve", "--mode", "peer", "--connect", args.router,
             "--listen", f"tcp/127.0.0.1:{free_port()}"],
            cwd=REPO, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=log)
        try:
            t0 = time.perf_counter()
            # Up to 0.05 * (2^10 - 1) = 51 s of retries; it returns as soon as one is answered.
            with Natmo(args.router, retries=10, retry_delay=0.05) as bus:
                up = time.perf_counter() - t0
                expect(bus.retried >= 1, f"answered at once ({bus.queries} queries): the "
                                         f"service was up before the first query")
                expect(bus.service is not None and bus.service.protocol == 1,
                       f"protocol {bus.service}")
                r = bus.nav("star_boxes", [6.0, 6.0])
                expect(r.free and 0.0 <= r.phi < 1.0, f"nav through the router: {r}")
                NOTES.append(f"late service: answered after {bus.retried} retries, "
                             f"{up:.2f} s after its start")
            log.seek(0)
            text = log.read()
            m = re.search(r"natmo: serving on .*\(instance (\w+)\)", text)
            expect(m is not None, f"the late service said it serves:\n{text}")
            expect(bus.service.instance == m.group(1),
                   f"the instance that answered {bus.service.instance} is the late service "
                   f"{m.group(1)}")
        finally:
            serve.terminate()
            try:
                serve.wait(timeout=15)
            except subprocess.TimeoutExpired:
                serve.kill()
                serve.wait()
            log.close()
            os.unlink(log.name)

    for n in NOTES:
        print(f"note: {n}", file=sys.stderr)
    print(json.dumps({"passed": len(PASSED), "failed": FAILURES, "notes": NOTES,
                      "wall_s": round(time.perf_counter() - t_start, 3)}))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
