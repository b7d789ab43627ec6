#!/usr/bin/env python3
"""A MuJoCo arm driven by ``natmo/arm/{robot}``.

MuJoCo loads the arm's URDF and integrates its rigid-body dynamics at 500 Hz under gravity.
At every step the script sends the joint positions and velocities to natmo and applies the
reply's torques (``-kp*grad - kd*dq`` plus natmo's gravity torque) as ``qfrc_applied``. natmo
computes them from its own model of the arm; the physics is MuJoCo's, so the end effector
settles on the target only if natmo's kinematics and gravity agree with MuJoCo's reading of
the same URDF. The run ends when MuJoCo's end-effector body stays within ``--tolerance`` of
the target for ``--settle`` seconds.

    python mujoco_arm.py --connect tcp/127.0.0.1:7447 --robot scara --json

The default robot is ``scara``, not ``rr``: the RR arm of the paper carries its links as point
masses with zero inertia, which MuJoCo refuses ("mass and inertia of moving bodies must be
larger than mjMINVAL"). The SCARA also exercises gravity: its quill is vertical.

Exit status: 0 settled on the target, 1 not settled, 2 bad input or no service.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Sequence

os.environ.setdefault("MUJOCO_GL", "disable")  # simulation only: no OpenGL, before import

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from natmo_client import DEFAULT_ENDPOINT, Natmo, NatmoError  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

#: The compiler settings a URDF needs here: keep fixed-joint links (the end effector is often
#: one) and visual geoms, resolve mesh paths as given (they are made absolute below), and
#: give a link without <inertial> no mass, as URDF means (MuJoCo would otherwise infer one
#: from its collision geometry, which natmo's model does not have).
COMPILER = {
    "fusestatic": "false",
    "discardvisual": "false",
    "strippath": "false",
    "balanceinertia": "true",
    "inertiafromgeom": "false",
}

#: Mesh formats MuJoCo reads.
MESH_FORMATS = (".stl", ".obj", ".msh")


def parse_vector(text: str) -> list[float]:
    """``"a,b,..."`` as floats."""
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers separated by commas, got {text!r}") from None


def resolve_mesh(filename: str, urdf_dir: Path, package_paths: dict[str, Path]) -> Path | None:
    """A mesh reference of the URDF as a file path (``package://NAME/...`` through the
    ``.arm.toml``'s ``package_paths``, else relative to the URDF's folder)."""
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://"):].partition("/")
        root = package_paths.get(name)
        return root / rest if root is not None else None
    if filename.startswith("file://"):
        return Path(filename[len("file://"):])
    p = Path(filename)
    return p if p.is_absolute() else urdf_dir / p


def mujoco_urdf(urdf: Path, package_paths: dict[str, Path]) -> tuple[str, list[str]]:
    """The URDF's text prepared for MuJoCo: the ``<mujoco><compiler/></mujoco>`` block
    injected, mesh paths made absolute, and visuals MuJoCo cannot read (or find) dropped.
    Returns the text and notes on what was dropped."""
    tree = ET.parse(urdf)
    robot = tree.getroot()
    notes: list[str] = []
    for old in robot.findall("mujoco"):
        robot.remove(old)
    ext = ET.Element("mujoco")
    ET.SubElement(ext, "compiler", COMPILER)
    robot.insert(0, ext)
    for link in robot.findall("link"):
        for kind in ("visual", "collision"):
            for el in link.findall(kind):
                mesh = el.find("geometry/mesh")
                if mesh is None:
                    continue
                path = resolve_mesh(mesh.get("filename", ""), urdf.parent, package_paths)
                usable = (path is not None and path.is_file()
                          and path.suffix.lower() in MESH_FORMATS)
                if usable:
                    mesh.set("filename", str(path.resolve()))
                elif kind == "visual":
                    notes.append(f"link {link.get('name')}: visual mesh "
                                 f"{mesh.get('filename')} dropped (not a readable STL/OBJ)")
                    link.remove(el)
                else:
                    raise SystemExit(f"error: {urdf}: link {link.get('name')}: collision mesh "
                                     f"{mesh.get('filename')} cannot be read by MuJoCo")
    return ET.tostring(robot, encoding="unicode"), notes


def load_arm_toml(urdf: Path) -> dict:
    """The ``<stem>.arm.toml`` beside the URDF (empty when there is none)."""
    p = urdf.with_name(urdf.name[: -len(".urdf")] + ".arm.toml")
    if not p.is_file():
        return {}
    with p.open("rb") as f:
        return tomllib.load(f)


class JointMap:
    """natmo's joint order (``natmo/robot/{robot}``'s ``joints``) onto MuJoCo's qpos/qvel."""

    def __init__(self, model: mujoco.MjModel, names: Sequence[str]) -> None:
        mj_names = [model.joint(i).name for i in range(model.njnt)]
        missing = [n for n in names if n not in mj_names]
        extra = [n for n in mj_names if n not in names]
        if missing or extra:
            raise SystemExit(f"error: joints differ: natmo has {list(names)}, MuJoCo has "
                             f"{mj_names}")
        ids = [model.joint(n).id for n in names]
        self.qpos = np.array([model.jnt_qposadr[j] for j in ids])
        self.dof = np.array([model.jnt_dofadr[j] for j in ids])

    def q(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.qpos]

    def dq(self, data: mujoco.MjData) -> np.ndarray:
        return data.qvel[self.dof]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--connect", default=DEFAULT_ENDPOINT, help="natmo's endpoint")
    ap.add_argument("--config", help="a Zenoh JSON5 configuration for the client session")
    ap.add_argument("--robot", default="scara", help="a robot served by natmo")
    ap.add_argument("--urdf", type=Path,
                    help="the robot's URDF (default: robots/<robot>.urdf of this repository)")
    ap.add_argument("--target", type=parse_vector,
                    help="x,y,z Hooke target, base frame, m (default: the .arm.toml's)")
    ap.add_argument("--start", type=parse_vector,
                    help="start configuration in natmo's joint order (default: the .arm.toml's "
                         "home, else zeros)")
    ap.add_argument("--tolerance", type=float, default=1e-3, help="settled within this, m")
    ap.add_argument("--settle", type=float, default=0.2,
                    help="the end effector must stay within the tolerance this long, s")
    ap.add_argument("--max-time", type=float, default=30.0, help="simulated time limit, s")
    ap.add_argument("--timestep", type=float, default=0.002, help="MuJoCo's timestep, s")
    ap.add_argument("--no-gravity-compensation", action="store_true",
                    help="ask natmo for torques without its gravity term")
    ap.add_argument("--kp", type=float, help="stiffness override sent to natmo")
    ap.add_argument("--kd", type=float, help="damping override sent to natmo")
    ap.add_argument("--implicit-damping", action="store_true",
                    help="ask natmo for kd = 0 and put kd (--kd, else the .arm.toml's) into "
                         "MuJoCo's joint damping, which MuJoCo integrates implicitly: the same "
                         "law, stable at 500 Hz on light wrists")
    ap.add_argument("--no-contacts", action="store_true",
                    help="turn MuJoCo's contacts off (the arm is alone: they are self-contacts)")
    ap.add_argument("--timeout", type=float, default=5.0, help="seconds to wait per reply")
    ap.add_argument("--name", default="mujoco-arm",
                    help="this client's name in the service's Rerun view (natmo serve --rerun)")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON line")
    args = ap.parse_args(argv)

    urdf = args.urdf or REPO / "robots" / f"{args.robot}.urdf"
    if not urdf.is_file():
        print(f"error: {urdf}: no such URDF (give --urdf)", file=sys.stderr)
        return 2
    cfg = load_arm_toml(urdf)
    target = args.target or cfg.get("target")
    if target is None or len(target) != 3:
        print(f"error: {urdf}: no target (give --target x,y,z)", file=sys.stderr)
        return 2
    packages = {k: (urdf.parent / v) for k, v in cfg.get("package_paths", {}).items()}
    text, notes = mujoco_urdf(urdf, packages)
    for n in notes:
        print(f"mujoco_arm: note: {n}", file=sys.stderr)
    try:
        model = mujoco.MjModel.from_xml_string(text)
    except ValueError as e:
        # e.g. the RR arm: "mass and inertia of moving bodies must be larger than mjMINVAL"
        msg = " ".join(str(e).split())
        print(f"error: {urdf}: MuJoCo cannot load it: {msg}", file=sys.stderr)
        return 2
    model.opt.timestep = args.timestep
    extra = {"kp": args.kp, "kd": args.kd}
    if args.implicit_damping:
        kd = args.kd if args.kd is not None else cfg.get("kd")
        if kd is None:
            print("error: --implicit-damping needs --kd (no kd in the .arm.toml)",
                  file=sys.stderr)
            return 2
        extra["kd"] = 0.0
    if args.no_contacts:
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)

    try:
        bus = Natmo(args.connect, config_file=args.config, timeout=args.timeout,
                    name=args.name)
    except NatmoError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    with bus:
        try:
            info = bus.robot(args.robot)
        except NatmoError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        names = [j.name for j in info.joints]
        joints = JointMap(model, names)
        if args.implicit_damping:
            model.dof_damping[joints.dof] += kd
        ee_body = model.body(info.ee).id
        start = args.start if args.start is not None else cfg.get("home", [0.0] * len(names))
        if len(start) != len(names):
            ap.error(f"--start: {args.robot} has {len(names)} joints {names}")
        data.qpos[joints.qpos] = start
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)

        # natmo's model against MuJoCo's at the start: at rest qfrc_bias is the torque that
        # holds the arm against gravity, which is what natmo's "gravity" is.
        at_start = bus.robot(args.robot, start)
        gravity_mismatch = float(np.max(np.abs(
            np.asarray(at_start.gravity) - data.qfrc_bias[joints.dof])))
        target_v = np.asarray(target, dtype=float)
        gravity = not args.no_gravity_compensation

        queries0 = bus.queries
        wall0 = time.perf_counter()
        steps = 0
        settle_steps = max(1, math.ceil(args.settle / args.timestep))
        inside = 0
        max_ee_mismatch = 0.0
        max_contacts = 0
        error = float(np.linalg.norm(data.xpos[ee_body] - target_v))
        max_steps = math.ceil(args.max_time / args.timestep)
        unstable = False
        try:
            while True:
                # mj_step1 brings the kinematics (xpos) and contacts to the current state;
                # the torque goes in before mj_step2 integrates. Same as mj_step with the
                # torque computed from the state at the start of the step.
                mujoco.mj_step1(model, data)
                ee_mj = data.xpos[ee_body]
                error = float(np.linalg.norm(ee_mj - target_v))
                inside = inside + 1 if error < args.tolerance else 0
                max_contacts = max(max_contacts, int(data.ncon))
                if inside > settle_steps or steps >= max_steps:
                    break
                q, dq = joints.q(data), joints.dq(data)
                r = bus.arm(args.robot, q, dq, target=target_v, gravity=gravity, **extra)
                max_ee_mismatch = max(max_ee_mismatch,
                                      float(np.linalg.norm(np.asarray(r.ee) - ee_mj)))
                data.qfrc_applied[:] = 0.0
                data.qfrc_applied[joints.dof] = r.tau
                mujoco.mj_step2(model, data)
                steps += 1
                if data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
                    # MuJoCo has reset the state: the run is over.
                    unstable = True
                    break
        except NatmoError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        wall = time.perf_counter() - wall0
        queries = bus.queries - queries0

    reached = inside > settle_steps and not unstable
    summary = {
        "robot": args.robot,
        "reached": reached,
        "time_s": round(steps * args.timestep, 6),
        "steps": steps,
        "final_error_m": error,
        "settled_at_s": round((steps - inside + 1) * args.timestep, 6) if reached else None,
        "queries": queries,
        "target": list(map(float, target_v)),
        "start": list(map(float, start)),
        "final_q": [float(x) for x in joints.q(data)],
        "ee": info.ee,
        "joints": names,
        "max_ee_mismatch_m": max_ee_mismatch,
        "gravity_mismatch_at_start": gravity_mismatch,
        "max_contacts": max_contacts,
        "unstable": unstable,
        "timestep_s": args.timestep,
        "wall_s": round(wall, 3),
        "mean_query_ms": round(1e3 * wall / max(queries, 1), 4),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        state = (f"settled on the target at {summary['settled_at_s']:.3f} s" if reached
                 else f"did NOT settle on the target in {summary['time_s']:.3f} s")
        print(f"{args.robot}: MuJoCo {state} ({steps} steps, final error {error:.2e} m, "
              f"max {max_contacts} contacts); {queries} queries, "
              f"{summary['mean_query_ms']:.3f} ms each; natmo vs MuJoCo: ee "
              f"{max_ee_mismatch:.1e} m, gravity {gravity_mismatch:.1e}")
        if unstable:
            print(f"  MuJoCo found the simulation unstable at {summary['time_s']:.3f} s: the "
                  f"damping is too stiff for the timestep; try --implicit-damping")
    return 0 if reached else 1


if __name__ == "__main__":
    sys.exit(main())
