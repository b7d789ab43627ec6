#!/usr/bin/env python3
"""A point robot of unit mass driven through a natmo world by ``natmo/nav/{world}``.

The robot's dynamics are integrated here, in Python, at a fixed step (200 Hz by default);
every step asks the service for the control ``u = -kp*grad(phi) - kd*dq`` at the current
position and velocity and applies it as the acceleration. The run ends when the robot is
within ``--tolerance`` of the world's destination (from ``natmo/world/{world}``), or after
``--max-time`` seconds of simulated time.

    python point_robot.py --connect tcp/127.0.0.1:7447 --world star_boxes --json

Exit status: 0 reached, 1 not reached (or the robot left free space), 2 bad input or no
service.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from typing import Callable, Sequence

from natmo_client import DEFAULT_ENDPOINT, Natmo, NatmoError, NavReply, WorldReport

Vec = list[float]


def parse_vector(text: str) -> Vec:
    """``"x,y[,z]"`` as floats."""
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers separated by commas, got {text!r}") from None


def random_free_start(bus: Natmo, world: str, report: WorldReport, rng: random.Random,
                      tries: int = 1000) -> Vec:
    """A start drawn uniformly in the workspace's bounding box until natmo accepts it (a
    ``q`` outside free space is a ``bad_request``)."""
    center, rho = report.workspace.center, report.workspace.rho
    for _ in range(tries):
        q = [c + rng.uniform(-rho, rho) for c in center]
        try:
            bus.nav(world, q)
            return q
        except NatmoError as e:
            if e.kind != "bad_request":
                # Not expected for a point in or out of free space; say so and draw again.
                print(f"point_robot: note: start {q} gave {e.kind}: {e.message}",
                      file=sys.stderr)
    raise SystemExit(f"error: no free start found in {tries} draws in world {world!r}")


def simulate(
    control: Callable[[Vec, Vec], NavReply],
    q0: Sequence[float],
    goal: Sequence[float],
    dt: float,
    tolerance: float,
    max_time: float,
    integrator: str = "euler",
) -> dict:
    """Integrate ``ddq = u(q, dq)`` from rest at ``q0`` until ``|q - goal| < tolerance``.

    ``euler`` is semi-implicit (symplectic) Euler, one query per step; ``rk4`` is the classical
    Runge-Kutta step, four queries per step. Returns the run's figures."""
    n = len(q0)
    q, dq = [float(x) for x in q0], [0.0] * n
    steps, t = 0, 0.0
    max_phi = 0.0
    max_energy = 0.0

    def dist(p: Sequence[float]) -> float:
        return math.sqrt(sum((a - b) ** 2 for a, b in zip(p, goal)))

    def accel(p: Vec, v: Vec) -> Vec:
        nonlocal max_phi, max_energy
        r = control(p, v)
        max_phi = max(max_phi, r.phi)
        max_energy = max(max_energy, r.energy)
        return list(r.u)

    left_free = None
    d = dist(q)
    try:
        while d >= tolerance and t < max_time:
            if integrator == "euler":
                u = accel(q, dq)
                dq = [v + dt * a for v, a in zip(dq, u)]
                q = [p + dt * v for p, v in zip(q, dq)]
            else:
                k1v = accel(q, dq)
                k1x = dq
                q2 = [p + 0.5 * dt * v for p, v in zip(q, k1x)]
                v2 = [v + 0.5 * dt * a for v, a in zip(dq, k1v)]
                k2v = accel(q2, v2)
                q3 = [p + 0.5 * dt * v for p, v in zip(q, v2)]
                v3 = [v + 0.5 * dt * a for v, a in zip(dq, k2v)]
                k3v = accel(q3, v3)
                q4 = [p + dt * v for p, v in zip(q, v3)]
                v4 = [v + dt * a for v, a in zip(dq, k3v)]
                k4v = accel(q4, v4)
                q = [p + dt / 6 * (a + 2 * b + 2 * c + e)
                     for p, a, b, c, e in zip(q, k1x, v2, v3, v4)]
                dq = [v + dt / 6 * (a + 2 * b + 2 * c + e)
                      for v, a, b, c, e in zip(dq, k1v, k2v, k3v, k4v)]
            steps += 1
            t = steps * dt
            d = dist(q)
    except NatmoError as e:
        if e.kind != "bad_request":
            raise
        left_free = e.message
    return {
        "reached": left_free is None and d < tolerance,
        "left_free_space": left_free,
        "time_s": round(t, 6),
        "steps": steps,
        "final_q": q,
        "final_distance": d,
        "max_phi": max_phi,
        "min_phi_margin": 1.0 - max_phi,
        "max_energy": max_energy,
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--connect", default=DEFAULT_ENDPOINT, help="natmo's endpoint")
    ap.add_argument("--config", help="a Zenoh JSON5 configuration for the client session")
    ap.add_argument("--world", default="star_boxes", help="a world served by natmo")
    ap.add_argument("--start", type=parse_vector,
                    help="x,y[,z] start at rest (default: a random free start)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random start")
    ap.add_argument("--tolerance", type=float, default=1e-3,
                    help="reached means within this distance of the destination, m")
    ap.add_argument("--max-time", type=float, default=120.0,
                    help="give up after this much simulated time, s")
    ap.add_argument("--rate", type=float, default=200.0, help="integration rate, Hz")
    ap.add_argument("--integrator", choices=("euler", "rk4"), default="euler",
                    help="semi-implicit Euler (1 query per step) or RK4 (4 per step)")
    ap.add_argument("--timeout", type=float, default=5.0, help="seconds to wait per reply")
    ap.add_argument("--name", default="point-robot",
                    help="this client's name in the service's Rerun view (natmo serve --rerun)")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON line")
    args = ap.parse_args(argv)
    if not (args.rate > 0 and args.tolerance > 0 and args.max_time > 0):
        ap.error("--rate, --tolerance and --max-time must be > 0")

    try:
        bus = Natmo(args.connect, config_file=args.config, timeout=args.timeout,
                    name=args.name)
    except NatmoError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    with bus:
        try:
            report = bus.world(args.world)
        except NatmoError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        goal = list(report.destination)
        dim = len(goal)
        if args.start is not None:
            if len(args.start) != dim:
                ap.error(f"--start: world {args.world!r} is {dim}-D, got {len(args.start)} numbers")
            start = args.start
        else:
            start = random_free_start(bus, args.world, report, random.Random(args.seed))
        queries_before = bus.queries
        wall0 = time.perf_counter()
        try:
            run = simulate(
                lambda q, dq: bus.nav(args.world, q, dq),
                start, goal, 1.0 / args.rate, args.tolerance, args.max_time, args.integrator,
            )
        except NatmoError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        wall = time.perf_counter() - wall0
        queries = bus.queries - queries_before

    summary = {
        "world": args.world,
        "start": start,
        "destination": goal,
        "reached": run["reached"],
        "time_s": run["time_s"],
        "steps": run["steps"],
        "final_distance": run["final_distance"],
        "final_q": [float(x) for x in run["final_q"]],
        "min_phi_margin": run["min_phi_margin"],
        "max_energy_ratio": run["max_energy"] / report.kp,
        "left_free_space": run["left_free_space"],
        "integrator": args.integrator,
        "rate_hz": args.rate,
        "queries": queries,
        "wall_s": round(wall, 3),
        "mean_query_ms": round(1e3 * wall / max(queries, 1), 4),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        fmt = ", ".join(f"{x:.3f}" for x in start)
        state = "reached" if run["reached"] else "did NOT reach"
        print(f"{args.world}: from ({fmt}) {state} the destination in {run['time_s']:.2f} s "
              f"({run['steps']} steps, final distance {run['final_distance']:.2e}, "
              f"min 1-phi {run['min_phi_margin']:.3f}); {queries} queries, "
              f"{summary['mean_query_ms']:.3f} ms each")
        if run["left_free_space"]:
            print(f"  left free space: {run['left_free_space']}")
    return 0 if run["reached"] else 1


if __name__ == "__main__":
    sys.exit(main())
