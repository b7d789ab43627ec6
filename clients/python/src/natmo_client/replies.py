"""Typed replies: one frozen dataclass per reply shape of ``docs/interface.md``.

Each class is built from the decoded JSON by its ``from_json``. Vectors are tuples of floats,
matrices tuples of rows. The service may add reply fields (the interface promises only that
the listed ones do not change): fields this client does not know are ignored, and every
reply keeps the whole decoded object in ``raw`` (left out of ``==`` and ``repr``). A listed
field that is missing or of the wrong type is a :class:`~natmo_client.NatmoError` of kind
``protocol`` naming it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Tuple

from .errors import NatmoError

__all__ = [
    "ArmReply",
    "AttitudeReply",
    "Boundary",
    "CriticalPoint",
    "Gains",
    "Info",
    "Joint",
    "LinkPose",
    "Matrix",
    "NavReply",
    "PlanReply",
    "RobotReply",
    "SatelliteReply",
    "Vector",
    "WorldReport",
]

Vector = Tuple[float, ...]
Matrix = Tuple[Vector, ...]

_MISSING = object()


class _Fields:
    """Typed access to the fields of one reply object; errors name the reply and field."""

    def __init__(self, obj: Any, what: str) -> None:
        if not isinstance(obj, Mapping):
            raise NatmoError(f"{what}: expected a JSON object, got {obj!r:.80}", "protocol")
        self.obj = obj
        self.what = what

    def _bad(self, name: str, expected: str, got: Any) -> NatmoError:
        shown = "nothing" if got is _MISSING else f"{got!r:.80}"
        return NatmoError(f"{self.what}: field \"{name}\": expected {expected}, got {shown}",
                          "protocol")

    def _get(self, name: str, optional: bool) -> Any:
        v = self.obj.get(name, _MISSING)
        if v is _MISSING and optional:
            return None
        return v

    @staticmethod
    def _is_num(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    def num(self, name: str) -> float:
        v = self._get(name, False)
        if not self._is_num(v):
            raise self._bad(name, "a number", v)
        return float(v)

    def opt_num(self, name: str) -> Optional[float]:
        v = self._get(name, True)
        if v is None:
            return None
        if not self._is_num(v):
            raise self._bad(name, "a number or null", v)
        return float(v)

    def integer(self, name: str) -> int:
        v = self._get(name, False)
        if not isinstance(v, int) or isinstance(v, bool):
            raise self._bad(name, "an integer", v)
        return v

    def boolean(self, name: str) -> bool:
        v = self._get(name, False)
        if not isinstance(v, bool):
            raise self._bad(name, "true or false", v)
        return v

    def string(self, name: str) -> str:
        v = self._get(name, False)
        if not isinstance(v, str):
            raise self._bad(name, "a string", v)
        return v

    def opt_str(self, name: str) -> Optional[str]:
        v = self._get(name, True)
        if v is not None and not isinstance(v, str):
            raise self._bad(name, "a string or null", v)
        return v

    def strs(self, name: str, optional: bool = False) -> Tuple[str, ...]:
        v = self._get(name, optional)
        if v is None and optional:
            return ()
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise self._bad(name, "a list of strings", v)
        return tuple(v)

    def _as_vec(self, name: str, v: Any) -> Vector:
        if not isinstance(v, list) or not all(self._is_num(x) for x in v):
            raise self._bad(name, "a list of numbers", v)
        return tuple(float(x) for x in v)

    def vec(self, name: str) -> Vector:
        return self._as_vec(name, self._get(name, False))

    def opt_vec(self, name: str) -> Optional[Vector]:
        v = self._get(name, True)
        return None if v is None else self._as_vec(name, v)

    def mat(self, name: str) -> Matrix:
        v = self._get(name, False)
        if not isinstance(v, list):
            raise self._bad(name, "a list of rows", v)
        return tuple(self._as_vec(name, row) for row in v)

    def obj_list(self, name: str) -> List[Any]:
        v = self._get(name, False)
        if not isinstance(v, list):
            raise self._bad(name, "a list", v)
        return v

    def mapping(self, name: str) -> Mapping[str, Any]:
        v = self._get(name, False)
        if not isinstance(v, Mapping):
            raise self._bad(name, "an object", v)
        return v

    def any(self, name: str) -> Any:
        return self._get(name, True)


def _raw() -> Any:
    return field(default_factory=dict, repr=False, compare=False)


@dataclass(frozen=True)
class Info:
    """``natmo/info``: what the instance that answered serves."""

    version: str
    #: The protocol number (see :mod:`natmo_client.protocol`); ``None`` from a natmo that
    #: predates protocol numbers (the client refuses such a service unless told not to check).
    protocol: Optional[int]
    worlds: Tuple[str, ...]
    robots: Tuple[str, ...]
    satellites: Tuple[str, ...]
    planners: Tuple[str, ...]
    #: This instance's id (its liveliness token is ``natmo/@alive/{instance}``).
    instance: Optional[str]
    #: Files found at start-up that are not served, one line each.
    skipped: Tuple[str, ...]
    #: Edits of watched files that were refused and not yet fixed, one line each.
    reload_errors: Tuple[str, ...]
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "Info":
        f = _Fields(obj, "natmo/info reply")
        protocol = f.any("protocol")
        if protocol is not None and (isinstance(protocol, bool) or not isinstance(protocol, int)):
            raise f._bad("protocol", "an integer", protocol)
        return cls(
            version=f.string("version"),
            protocol=protocol,
            worlds=f.strs("worlds"),
            robots=f.strs("robots"),
            satellites=f.strs("satellites"),
            planners=f.strs("planners"),
            instance=f.opt_str("instance"),
            skipped=f.strs("skipped", optional=True),
            reload_errors=f.strs("reload_errors", optional=True),
            raw=obj,
        )


@dataclass(frozen=True)
class CriticalPoint:
    """One critical point of a world's certification census."""

    q: Vector
    #: The Morse index.
    index: int
    phi: float
    #: The Hessian's eigenvalues, ascending.
    eigenvalues: Vector
    degenerate: bool
    #: Whether it is the destination.
    destination: bool

    @classmethod
    def from_json(cls, obj: Any) -> "CriticalPoint":
        f = _Fields(obj, "critical point")
        return cls(q=f.vec("q"), index=f.integer("index"), phi=f.num("phi"),
                   eigenvalues=f.vec("eigenvalues"), degenerate=f.boolean("degenerate"),
                   destination=f.boolean("destination"))


@dataclass(frozen=True)
class Boundary:
    """The workspace or one obstacle of a world report, with its fitted star model."""

    name: str
    #: The shape keyword of the world file (``ball``, ``cuboid``, ``polygon``, ...).
    shape: str
    #: The star centre, m.
    center: Vector
    #: The fitted model radius, m.
    rho: float
    fit_error: float
    margin: float
    #: Whether the envelope is the shape itself.
    exact: bool
    #: The shape as given in the file.
    params: Any
    #: For a part of a compound obstacle: the part it is attached to.
    parent: Optional[str] = None
    junction: Optional[Vector] = None
    collar: Optional[float] = None

    @classmethod
    def from_json(cls, obj: Any) -> "Boundary":
        f = _Fields(obj, "world boundary")
        return cls(name=f.string("name"), shape=f.string("shape"), center=f.vec("center"),
                   rho=f.num("rho"), fit_error=f.num("fit_error"), margin=f.num("margin"),
                   exact=f.boolean("exact"), params=f.any("params"), parent=f.opt_str("parent"),
                   junction=f.opt_vec("junction"), collar=f.opt_num("collar"))


@dataclass(frozen=True)
class WorldReport:
    """``natmo/world/{world}`` (and the reply to a world load): the certification report.

    ``raw`` holds the whole report (census sizes, tuning steps, the proof, ...)."""

    name: str
    #: The file it came from (``bus:{name}`` for a world loaded over the bus).
    path: str
    dim: int
    destination: Vector
    certified: bool
    #: ``"sampled"`` or ``"proved"``.
    certificate: str
    #: ``"koditschek_rimon"`` or ``"conditioned"``.
    form: str
    k: float
    #: The purging parameter (``None`` for a sphere world and for compact switches).
    lambda_: Optional[float]
    #: ``"compact"`` or ``"analytic"`` (``None`` for a sphere world).
    transform: Optional[str]
    collars: Optional[Vector]
    #: The tuned proportional gain, m²/s².
    kp: float
    #: The tuned damping gain, 1/s.
    kd: float
    euler_characteristic: int
    critical_points: Tuple[CriticalPoint, ...]
    workspace: Boundary
    obstacles: Tuple[Boundary, ...]
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "WorldReport":
        f = _Fields(obj, "world report")
        return cls(
            name=f.string("name"),
            path=f.string("path"),
            dim=f.integer("dim"),
            destination=f.vec("destination"),
            certified=f.boolean("certified"),
            certificate=f.string("certificate"),
            form=f.string("form"),
            k=f.num("k"),
            lambda_=f.opt_num("lambda"),
            transform=f.opt_str("transform"),
            collars=f.opt_vec("collars"),
            kp=f.num("kp"),
            kd=f.num("kd"),
            euler_characteristic=f.integer("euler_characteristic"),
            critical_points=tuple(CriticalPoint.from_json(p)
                                  for p in f.obj_list("critical_points")),
            workspace=Boundary.from_json(f.mapping("workspace")),
            obstacles=tuple(Boundary.from_json(o) for o in f.obj_list("obstacles")),
            raw=obj,
        )


@dataclass(frozen=True)
class NavReply:
    """``natmo/nav/{world}``: the navigation function and its feedback at ``q``."""

    #: φ(q) in [0, 1): 0 at the destination, 1 on every boundary.
    phi: float
    #: ∇φ(q), 1/m.
    grad: Vector
    #: The command, m/s² (unit mass): ``-kp*grad - kd*dq``, or the law's under limits.
    u: Vector
    #: ½|dq|² + kp·φ.
    energy: float
    #: Always true (a ``q`` outside free space is a ``bad_request``).
    free: bool
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "NavReply":
        f = _Fields(obj, "nav reply")
        return cls(phi=f.num("phi"), grad=f.vec("grad"), u=f.vec("u"),
                   energy=f.num("energy"), free=f.boolean("free"), raw=obj)


@dataclass(frozen=True)
class ArmReply:
    """``natmo/arm/{robot}``: joint torques of the arm's navigation law."""

    #: ``-kp*grad - kd*dq`` (plus the gravity torque when asked), N·m (N for prismatic).
    tau: Vector
    #: φ_W(g(q)).
    phi: float
    #: The gradient in joint space.
    grad: Vector
    #: g(q): the end effector's origin in the base frame, m.
    ee: Vector
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "ArmReply":
        f = _Fields(obj, "arm reply")
        return cls(tau=f.vec("tau"), phi=f.num("phi"), grad=f.vec("grad"), ee=f.vec("ee"),
                   raw=obj)


@dataclass(frozen=True)
class Joint:
    """A degree of freedom of an arm, in the order of ``q``."""

    name: str
    #: ``revolute``, ``continuous`` or ``prismatic``.
    type: str
    #: Limits, ``None`` when unbounded.
    lower: Optional[float]
    upper: Optional[float]

    @classmethod
    def from_json(cls, obj: Any) -> "Joint":
        f = _Fields(obj, "joint")
        return cls(name=f.string("name"), type=f.string("type"), lower=f.opt_num("lower"),
                   upper=f.opt_num("upper"))


@dataclass(frozen=True)
class LinkPose:
    """A link's pose in the base frame: origin (m) and rotation (rows)."""

    xyz: Vector
    R: Matrix

    @classmethod
    def from_json(cls, obj: Any) -> "LinkPose":
        f = _Fields(obj, "link pose")
        return cls(xyz=f.vec("xyz"), R=f.mat("R"))


@dataclass(frozen=True)
class Gains:
    """The default gains of ``natmo/arm/{robot}``."""

    kp: float
    kd: float

    @classmethod
    def from_json(cls, obj: Any) -> "Gains":
        f = _Fields(obj, "gains")
        return cls(kp=f.num("kp"), kd=f.num("kd"))


@dataclass(frozen=True)
class RobotReply:
    """``natmo/robot/{robot}`` (and the reply to a robot load): kinematics at ``q``."""

    #: The URDF's robot name.
    robot: str
    joints: Tuple[Joint, ...]
    #: Every link's pose at ``q``, by link name.
    links: Dict[str, LinkPose]
    #: The end-effector link.
    ee: str
    ee_xyz: Vector
    #: 6 rows (linear, then angular) of n columns.
    jacobian: Matrix
    #: The joint torques that hold ``q`` against gravity.
    gravity: Vector
    #: ``None`` in the reply to a load.
    gains: Optional[Gains]
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "RobotReply":
        f = _Fields(obj, "robot reply")
        gains = f.any("gains")
        return cls(
            robot=f.string("robot"),
            joints=tuple(Joint.from_json(j) for j in f.obj_list("joints")),
            links={str(k): LinkPose.from_json(v) for k, v in f.mapping("links").items()},
            ee=f.string("ee"),
            ee_xyz=f.vec("ee_xyz"),
            jacobian=f.mat("jacobian"),
            gravity=f.vec("gravity"),
            gains=None if gains is None else Gains.from_json(gains),
            raw=obj,
        )


@dataclass(frozen=True)
class SatelliteReply:
    """``natmo/satellite/{satellite}``: the satellite file's model."""

    name: str
    #: M, kg·m² (rows).
    inertia: Matrix
    #: P (rows).
    potential: Matrix
    #: K₂, N·m·s/rad (rows).
    damping: Matrix
    #: k_p, N·m.
    stiffness: float
    warp: float
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "SatelliteReply":
        f = _Fields(obj, "satellite reply")
        return cls(name=f.string("name"), inertia=f.mat("inertia"), potential=f.mat("potential"),
                   damping=f.mat("damping"), stiffness=f.num("stiffness"), warp=f.num("warp"),
                   raw=obj)


@dataclass(frozen=True)
class AttitudeReply:
    """``natmo/attitude/{satellite}``: the tracking law's torque and its errors."""

    #: Body torque, N·m.
    torque: Vector
    #: The modified trace φ_T(E).
    phi: float
    #: The attitude error DᵀR (rows).
    E: Matrix
    #: The rate error ω − Eᵀd, rad/s.
    e: Vector
    #: ½eᵀMe + k_p φ_T(E), J.
    energy: float
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "AttitudeReply":
        f = _Fields(obj, "attitude reply")
        return cls(torque=f.vec("torque"), phi=f.num("phi"), E=f.mat("E"), e=f.vec("e"),
                   energy=f.num("energy"), raw=obj)


@dataclass(frozen=True)
class PlanReply:
    """``natmo/plan/{planner}/{world}``: a planned path."""

    #: ``exact``, ``approximate``, ``timeout``, ``invalid_start``, ``invalid_goal`` or
    #: ``infeasible``.
    status: str
    #: Waypoints from the start (empty without a path).
    path: Matrix
    length: float
    time_s: float
    iterations: int
    raw: Mapping[str, Any] = _raw()

    @classmethod
    def from_json(cls, obj: Any) -> "PlanReply":
        f = _Fields(obj, "plan reply")
        return cls(status=f.string("status"), path=f.mat("path"), length=f.num("length"),
                   time_s=f.num("time_s"), iterations=f.integer("iterations"), raw=obj)
