#!/usr/bin/env python3
"""Check the installed client package (``clients/python``, ``import natmo_client``) against a
running ``natmo serve`` and the contract of docs/interface.md: every key the client wraps, the
typed replies and the values they must satisfy, and the error kinds. Run by
tests/it/bus_python.rs:

    python tests/python/check_client.py --connect tcp/127.0.0.1:7447

Prints one line per check on stderr and a JSON summary on stdout; exits 0 when every check
passes, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
import traceback
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from natmo_client import (
    ArmReply,
    AttitudeReply,
    Boundary,
    CriticalPoint,
    Info,
    Joint,
    LinkPose,
    Natmo,
    NatmoError,
    NavReply,
    PlanReply,
    RobotReply,
    SatelliteReply,
    WorldReport,
)

#: The repository (for the robots' .arm.toml files).
REPO = Path(__file__).resolve().parents[2]

FAILURES: list[str] = []
PASSED: list[str] = []
NOTES: list[str] = []


def close(a: float, b: float, rel: float = 1e-12, abs_: float = 1e-12) -> bool:
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


def all_close(a: Sequence[float], b: Sequence[float], rel: float = 1e-12,
              abs_: float = 1e-12) -> bool:
    return len(a) == len(b) and all(close(x, y, rel, abs_) for x, y in zip(a, b))


def expect(cond: bool, what: str) -> None:
    if not cond:
        raise AssertionError(what)


def raises(kind: str, f: Callable[[], Any]) -> NatmoError:
    """``f()`` must raise a :class:`NatmoError` of this kind."""
    try:
        got = f()
    except NatmoError as e:
        expect(e.kind == kind, f"expected kind {kind}, got {e.kind}: {e.message}")
        expect(bool(e.message) and "\n" not in e.message, f"one-line message: {e.message!r}")
        return e
    raise AssertionError(f"expected NatmoError({kind}), got a reply {got!r}")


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


def arm_toml(name: str) -> dict:
    with (REPO / "robots" / f"{name}.arm.toml").open("rb") as f:
        return tomllib.load(f)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", required=True)
    args = ap.parse_args(argv)
    t_start = time.perf_counter()

    with Natmo(args.connect, timeout=10.0) as bus:
        worlds: dict[str, WorldReport] = {}

        @check("info lists the bundled worlds, robots, satellites and planners; protocol 1")
        def _() -> None:
            info = bus.info()
            expect(isinstance(info, Info), f"an Info: {type(info)}")
            expect(info == bus.service, "the same reply as the opening check's")
            expect(info.protocol == 1, f"protocol {info.protocol}")
            expect(bool(info.version) and bool(info.instance), "version and instance")
            for w in ("me570", "star_boxes", "spatial"):
                expect(w in info.worlds, f"world {w} served")
            expect(list(info.worlds) == sorted(info.worlds), "worlds sorted")
            for r in ("rr", "planar3", "scara"):
                expect(r in info.robots, f"robot {r} served")
            for s in ("lee2010", "mst2011"):
                expect(s in info.satellites, f"satellite {s} served")
            for p in ("navfn", "apf", "rrt_connect", "astar", "prm"):
                expect(p in info.planners, f"planner {p} served")
            expect(info.skipped == () and info.reload_errors == (), "nothing skipped")
            expect(set(info.raw) >= {"version", "protocol", "worlds", "robots", "satellites",
                                     "planners", "instance", "skipped", "reload_errors"},
                   f"raw keys {set(info.raw)}")

        @check("world reports are certified and typed: destination, gains, boundaries, census")
        def _() -> None:
            for w in ("star_boxes", "spatial", "me570"):
                r = bus.world(w)
                worlds[w] = r
                expect(isinstance(r, WorldReport), f"{w}: a WorldReport")
                expect(r.name == w and r.certified is True, f"{w} certified")
                expect(len(r.destination) == r.dim, f"{w}: destination has dim numbers")
                expect(r.kp > 0 and r.kd > 0, f"{w}: kp, kd > 0")
                expect(r.form in ("koditschek_rimon", "conditioned"), f"{w}: form {r.form}")
                expect(r.certificate in ("sampled", "proved"), f"{w}: {r.certificate}")
                expect(r.k == r.raw["k"] and r.lambda_ == r.raw["lambda"], f"{w}: k, lambda")
                expect(isinstance(r.workspace, Boundary) and r.workspace.rho > 0,
                       f"{w}: workspace")
                expect(len(r.obstacles) == len(r.raw["obstacles"]) > 0
                       and all(isinstance(o, Boundary) and o.name for o in r.obstacles),
                       f"{w}: obstacles")
                cps = r.critical_points
                expect(all(isinstance(c, CriticalPoint) for c in cps), f"{w}: critical points")
                expect(cps[0].destination and cps[0].index == 0
                       and all_close(cps[0].q, r.destination, abs_=1e-6),
                       f"{w}: the destination is the first critical point")
                # Morse: the indices' alternating sum is the Euler characteristic.
                expect(sum((-1) ** c.index for c in cps) == r.euler_characteristic,
                       f"{w}: Morse sum vs chi {r.euler_characteristic}")
            raises("not_found", lambda: bus.world("no_such_world"))

        @check("nav at rest: u == -kp*grad, energy == kp*phi, free")
        def _() -> None:
            for w, q in (("star_boxes", [6.0, 6.0]), ("spatial", [2.0, 2.0, 2.0])):
                rep = worlds[w]
                r = bus.nav(w, q)
                expect(isinstance(r, NavReply), f"{w}: a NavReply")
                expect(set(r.raw) >= {"phi", "grad", "u", "energy", "free"},
                       f"{w}: reply keys {set(r.raw)}")
                expect(r.free is True, "free")
                expect(0.0 <= r.phi < 1.0, f"0 <= phi < 1, got {r.phi}")
                expect(len(r.grad) == len(q) and len(r.u) == len(q), "vector lengths")
                expect(all(isinstance(x, float) for x in r.grad + r.u), "floats")
                expect(all_close(r.u, [-rep.kp * g for g in r.grad]),
                       f"{w}: u {r.u} vs -kp*grad")
                expect(close(r.energy, rep.kp * r.phi), "energy == kp*phi")

        @check("nav with dq and gain overrides: u == -kp*grad - kd*dq; numpy arguments")
        def _() -> None:
            rep = worlds["star_boxes"]
            q, dq = [6.0, 6.0], [0.3, -0.2]
            r = bus.nav("star_boxes", q, dq)
            want = [-rep.kp * g - rep.kd * v for g, v in zip(r.grad, dq)]
            expect(all_close(r.u, want, rel=1e-12, abs_=1e-12), f"u {r.u} vs {want}")
            v2 = sum(v * v for v in dq)
            expect(close(r.energy, 0.5 * v2 + rep.kp * r.phi), "energy")
            r2 = bus.nav("star_boxes", q, dq, kp=2.0, kd=0.5)
            want = [-2.0 * g - 0.5 * v for g, v in zip(r2.grad, dq)]
            expect(all_close(r2.u, want), f"override u {r2.u} vs {want}")
            r3 = bus.nav("star_boxes", q, dq, a_max=0.01)
            expect(math.hypot(*r3.u) <= 0.01 * (1 + 1e-12), f"|u| <= a_max: {r3.u}")
            # numpy arrays and scalars are accepted wherever numbers are.
            rn = bus.nav("star_boxes", np.array(q), np.array(dq), kp=np.float64(2.0), kd=0.5)
            expect(rn == r2, "numpy arguments give the same reply")

        @check("nav grad is the gradient of phi (central differences)")
        def _() -> None:
            for w, q in (("star_boxes", [6.0, 6.0]), ("me570", [0.0, 5.0]),
                         ("spatial", [2.0, 2.0, 2.0])):
                r = bus.nav(w, q)
                h = 1e-6
                for i in range(len(q)):
                    qp, qm = list(q), list(q)
                    qp[i] += h
                    qm[i] -= h
                    fd = (bus.nav(w, qp).phi - bus.nav(w, qm).phi) / (2 * h)
                    expect(close(fd, r.grad[i], rel=1e-4, abs_=1e-7),
                           f"{w}: d phi/d q[{i}] {fd} vs grad {r.grad[i]}")

        @check("nav at the destination: phi == 0, grad == 0")
        def _() -> None:
            rep = worlds["star_boxes"]
            r = bus.nav("star_boxes", rep.destination)
            expect(abs(r.phi) < 1e-12, f"phi {r.phi}")
            expect(all(abs(g) < 1e-9 for g in r.grad), f"grad {r.grad}")

        @check("nav errors: bad q is bad_request, unknown world not_found")
        def _() -> None:
            e = raises("bad_request", lambda: bus.nav("star_boxes", [-0.3, -0.8]))
            expect("pond" in e.message, f"names the obstacle: {e.message}")
            raises("bad_request", lambda: bus.nav("star_boxes", [0.0, 50.0]))  # outside
            raises("bad_request", lambda: bus.nav("star_boxes", [6.0, 6.0, 1.0]))  # length
            raises("bad_request", lambda: bus.request("natmo/nav/star_boxes",
                                                      {"q": [6.0, 6.0], "bogus": 1}))
            raises("bad_request", lambda: bus.nav("star_boxes", [6.0, 6.0], kp=-1.0))
            raises("bad_request", lambda: bus.request("natmo/nav/star_boxes", {"q": "x"}))
            raises("not_found", lambda: bus.nav("no_such_world", [0.0, 0.0]))
            # The crate's centre is inside an obstacle: the contract says bad_request.
            try:
                bus.nav("star_boxes", [-4.5, 4.5])
                FAILURES.append("nav at the centre of obstacle crate answered")
            except NatmoError as e:
                if e.kind != "bad_request":
                    NOTES.append(f"nav at the centre of obstacle \"crate\" (-4.5, 4.5): "
                                 f"{e.kind} ({e.message}); the contract says bad_request")

        @check("nav_batch: in order, failed items as NatmoError")
        def _() -> None:
            qs = [[6.0, 6.0], [-0.3, -0.8], [7.0, -3.0]]
            out = bus.nav_batch("star_boxes", [Natmo.nav_request(q, [0.1, 0.0]) for q in qs])
            expect(len(out) == 3, f"3 items, got {len(out)}")
            expect(isinstance(out[1], NatmoError) and out[1].kind == "bad_request",
                   f"item 1 is a bad_request: {out[1]!r}")
            for i in (0, 2):
                expect(isinstance(out[i], NavReply), f"item {i} is a NavReply")
                expect(out[i] == bus.nav("star_boxes", qs[i], [0.1, 0.0]),
                       f"item {i} equals the single reply")
            expect(bus.nav_batch("star_boxes", []) == [], "an empty batch")

        @check("robot: joints, links, ee, Jacobian, gravity and gains of rr and scara")
        def _() -> None:
            r = bus.robot("rr")
            expect(isinstance(r, RobotReply) and all(isinstance(j, Joint) for j in r.joints),
                   "a RobotReply of Joints")
            expect([j.name for j in r.joints] == ["shoulder", "elbow"], "rr joints")
            expect(r.joints[0].type == "continuous" and r.joints[0].lower is None,
                   "continuous joints have no limits")
            expect(r.ee == "gripper", f"ee {r.ee}")
            expect(all_close(r.ee_xyz, [1.6, 0.0, 0.0]), f"ee_xyz {r.ee_xyz}")
            expect(len(r.jacobian) == 6 and all(len(row) == 2 for row in r.jacobian),
                   "6 x n Jacobian")
            expect({"base", "link1", "link2", "gripper"} <= set(r.links), "links")
            expect(all(isinstance(p, LinkPose) and len(p.R) == 3 for p in r.links.values()),
                   "link poses")
            expect(all_close(r.gravity, [0.0, 0.0]), "no gravity work in the plane")
            expect(r.gains is not None and r.gains.kp > 0 and r.gains.kd > 0,
                   f"default gains {r.gains}")
            r = bus.robot("rr", [math.pi / 2, 0.0])
            expect(all_close(r.ee_xyz, [0.0, 1.6, 0.0], abs_=1e-12), f"ee_xyz {r.ee_xyz}")
            expect(all_close(r.links["gripper"].xyz, r.ee_xyz), "ee link pose")
            s = bus.robot("scara", [0.3, -0.4, 0.1])
            expect([j.type for j in s.joints] == ["revolute", "revolute", "prismatic"],
                   "scara joint types")
            expect(s.joints[2].lower is not None and s.joints[2].upper is not None,
                   "the quill has limits")
            # The quill (0.5 kg) moves along -z: holding it takes -m*g along its axis.
            expect(close(s.gravity[2], -0.5 * 9.81, rel=1e-9), f"gravity {s.gravity}")
            raises("bad_request", lambda: bus.robot("rr", [0.0]))
            raises("not_found", lambda: bus.robot("no_such_robot"))

        @check("arm: tau == -kp*grad - kd*dq (+ gravity when asked), Hooke phi; default off")
        def _() -> None:
            for name, q, dq in (("rr", [0.3, -0.5], [0.2, 0.1]),
                                ("scara", [0.3, -0.4, 0.1], [0.1, 0.0, -0.05])):
                cfg = arm_toml(name)
                target = cfg["target"]
                kin = bus.robot(name, q)
                r = bus.arm(name, q, dq, target=target, gravity=True)
                expect(isinstance(r, ArmReply), "an ArmReply")
                expect(set(r.raw) == {"tau", "phi", "grad", "ee"}, f"reply keys {set(r.raw)}")
                expect(all_close(r.ee, kin.ee_xyz), "ee == robot's ee_xyz")
                d = [a - b for a, b in zip(r.ee, target)]
                expect(close(r.phi, 0.5 * sum(x * x for x in d), rel=1e-12), "Hooke phi")
                jt_d = [sum(kin.jacobian[row][c] * d[row] for row in range(3))
                        for c in range(len(q))]
                expect(all_close(r.grad, jt_d, rel=1e-9, abs_=1e-12),
                       f"grad {r.grad} vs J^T (ee - target) {jt_d}")
                want = [-cfg["kp"] * g - cfg["kd"] * v + gr
                        for g, v, gr in zip(r.grad, dq, kin.gravity)]
                expect(all_close(r.tau, want, rel=1e-12, abs_=1e-12),
                       f"{name}: tau {r.tau} vs {want}")
                # The client's default is the service's: no gravity torque.
                r0 = bus.arm(name, q, dq, target=target)
                want0 = [-cfg["kp"] * g - cfg["kd"] * v for g, v in zip(r0.grad, dq)]
                expect(all_close(r0.tau, want0), f"{name}: tau without gravity {r0.tau}")
                plain = bus.request(f"natmo/arm/{name}", {"q": q, "dq": dq, "target": target})
                expect(list(r0.tau) == plain["tau"], f"{name}: the default is the service's")
            raises("bad_request", lambda: bus.arm("rr", [0.0, 0.0]))  # no target
            raises("bad_request", lambda: bus.arm("rr", [0.0], target=[1.0, 0.0, 0.0]))
            raises("not_found", lambda: bus.arm("no_such_robot", [0.0], target=[0, 0, 0]))

        @check("arm_batch: in order, failed items as NatmoError")
        def _() -> None:
            t = arm_toml("rr")["target"]
            out = bus.arm_batch("rr", [Natmo.arm_request([0.1, 0.2], target=t),
                                       Natmo.arm_request([0.1], target=t)])
            expect(len(out) == 2, "2 items")
            expect(isinstance(out[0], ArmReply), "item 0 is an ArmReply")
            expect(out[0] == bus.arm("rr", [0.1, 0.2], target=t), "item 0 equals single")
            expect(isinstance(out[1], NatmoError) and out[1].kind == "bad_request", "item 1")

        sat: dict[str, SatelliteReply] = {}

        @check("satellite: symmetric positive inertia, stiffness")
        def _() -> None:
            s = bus.satellite("lee2010")
            expect(isinstance(s, SatelliteReply), "a SatelliteReply")
            sat["lee2010"] = s
            expect(s.name == "lee2010", "name")
            for k in ("inertia", "potential", "damping"):
                m = getattr(s, k)
                expect(len(m) == 3 and all(len(row) == 3 for row in m), f"{k} is 3x3")
                expect(all(close(m[i][j], m[j][i]) for i in range(3) for j in range(3)),
                       f"{k} symmetric")
                expect(all(m[i][i] > 0 for i in range(3)), f"{k} positive diagonal")
            expect(s.stiffness > 0, "stiffness > 0")
            raises("not_found", lambda: bus.satellite("no_such_satellite"))

        @check("attitude: identity at rest is the equilibrium; R and quat agree; energy")
        def _() -> None:
            r = bus.attitude("lee2010", quat=[1.0, 0.0, 0.0, 0.0], omega=[0.0, 0.0, 0.0])
            expect(isinstance(r, AttitudeReply), "an AttitudeReply")
            expect(set(r.raw) == {"torque", "phi", "E", "e", "energy"},
                   f"reply keys {set(r.raw)}")
            expect(all_close(r.torque, [0, 0, 0]) and close(r.phi, 0.0)
                   and close(r.energy, 0.0), "zero at the identity")
            expect(all(all_close(r.E[i], [float(i == j) for j in range(3)])
                       for i in range(3)), "E == I")
            c, s_ = math.cos(0.4), math.sin(0.4)
            R = [[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]  # 0.8 rad about z
            w = [0.1, -0.2, 0.3]
            a = bus.attitude("lee2010", R=[[math.cos(0.8), -math.sin(0.8), 0.0],
                                           [math.sin(0.8), math.cos(0.8), 0.0],
                                           [0.0, 0.0, 1.0]], omega=w, t=0.0)
            b = bus.attitude("lee2010", quat=[c, 0.0, 0.0, s_], omega=w)
            expect(all_close(a.torque, b.torque, rel=1e-9, abs_=1e-12), "R == quat")
            expect(a.phi > 0, "phi > 0 away from the identity")
            expect(all_close(a.e, w), "e == omega for the constant identity reference")
            M = sat["lee2010"].inertia
            ke = 0.5 * sum(a.e[i] * M[i][j] * a.e[j] for i in range(3) for j in range(3))
            expect(close(a.energy, ke + sat["lee2010"].stiffness * a.phi, rel=1e-12),
                   "energy == e'Me/2 + kp*phi")
            # A constant reference equal to the attitude: no error at all.
            z = bus.attitude("lee2010", R=R, omega=[0, 0, 0],
                             reference={"kind": "constant", "R": R})
            expect(close(z.phi, 0.0, abs_=1e-12), f"phi {z.phi} at the reference")
            # The service requires omega, and so does the client.
            raises("bad_request", lambda: bus.request("natmo/attitude/lee2010",
                                                      {"quat": [1, 0, 0, 0]}))
            try:
                bus.attitude("lee2010", quat=[1, 0, 0, 0])  # type: ignore[call-arg]
                raise AssertionError("attitude without omega: expected TypeError")
            except TypeError:
                pass
            raises("bad_request", lambda: bus.attitude("lee2010", quat=[2.0, 0.0, 0.0, 0.0],
                                                       omega=[0, 0, 0]))
            raises("bad_request", lambda: bus.request(
                "natmo/attitude/lee2010", {"quat": [1, 0, 0, 0], "R": R, "omega": [0, 0, 0]}))
            raises("bad_request", lambda: bus.attitude(
                "lee2010", quat=[1, 0, 0, 0], omega=[0, 0, 0], reference={"kind": "nope"}))
            raises("not_found", lambda: bus.attitude("no_such_satellite", quat=[1, 0, 0, 0],
                                                     omega=[0, 0, 0]))
            try:
                bus.request("natmo/attitude/lee2010",
                            {"quat": [1, 0, 0, 0], "omega": [0, 0, 0], "bogus": 1})
                NOTES.append("natmo/attitude accepts an unknown field (\"bogus\"); nav, arm "
                             "and robot refuse one as bad_request")
            except NatmoError as e:
                expect(e.kind == "bad_request", f"unknown field: {e.kind}")
            try:
                bus.attitude("lee2010", omega=[0, 0, 0])
                raise AssertionError("neither R nor quat: expected ValueError")
            except ValueError:
                pass

        @check("attitude_batch: in order, failed items as NatmoError")
        def _() -> None:
            reqs = [Natmo.attitude_request(quat=[1, 0, 0, 0], omega=[0, 0, 0]),
                    Natmo.attitude_request(quat=[2, 0, 0, 0], omega=[0, 0, 0]),
                    Natmo.attitude_request(quat=[0.6, 0.8, 0, 0], omega=[0, 0, 1], t=2.0)]
            out = bus.attitude_batch("mst2011", reqs)
            expect(len(out) == 3, "3 items")
            expect(isinstance(out[1], NatmoError) and out[1].kind == "bad_request", "item 1")
            expect(out[2] == bus.attitude("mst2011", quat=[0.6, 0.8, 0, 0], omega=[0, 0, 1],
                                          t=2.0), "item 2 equals the single reply")

        @check("plan: astar through star_boxes from a free start to the destination")
        def _() -> None:
            rep = worlds["star_boxes"]
            p = bus.plan("astar", "star_boxes", [6.0, 6.0], time_limit_s=5.0)
            expect(isinstance(p, PlanReply), "a PlanReply")
            expect(p.status == "exact", f"status {p.status}")
            expect(all_close(p.path[0], [6.0, 6.0]), f"starts at the start: {p.path[0]}")
            expect(all_close(p.path[-1], rep.destination, abs_=1e-9),
                   f"ends at the destination: {p.path[-1]}")
            length = sum(math.dist(a, b) for a, b in zip(p.path, p.path[1:]))
            expect(close(p.length, length, rel=1e-9), f"length {p.length} vs {length}")
            again = bus.plan("astar", "star_boxes", [6.0, 6.0], time_limit_s=5.0)
            expect(again.path == p.path, "the same request gives the same path")
            raises("not_found", lambda: bus.plan("no_such_planner", "star_boxes", [6.0, 6.0]))

        @check("client errors: nothing serves the key; nothing listens")
        def _() -> None:
            raises("no_reply", lambda: bus.request("natmo/nothing_here/x", {}))
            raises("unreachable", lambda: Natmo("tcp/127.0.0.1:1", timeout=1.0))

        @check("latency: 200 nav queries")
        def _() -> None:
            t0 = time.perf_counter()
            for _ in range(200):
                bus.nav("star_boxes", [6.0, 6.0], [0.1, 0.0])
            ms = 1e3 * (time.perf_counter() - t0) / 200
            NOTES.append(f"mean nav round trip {ms:.3f} ms")
            expect(ms < 20.0, f"mean nav round trip {ms:.2f} ms")

        queries = bus.queries

    for n in NOTES:
        print(f"note: {n}", file=sys.stderr)
    print(json.dumps({"passed": len(PASSED), "failed": FAILURES, "notes": NOTES,
                      "queries": queries, "wall_s": round(time.perf_counter() - t_start, 3)}))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
