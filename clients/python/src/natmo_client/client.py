"""The client session, :class:`Natmo`."""

from __future__ import annotations

import json
import time
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, TypeVar, Union

import zenoh

from .errors import NatmoError
from .protocol import PROTOCOL, check_protocol
from .replies import (
    ArmReply,
    AttitudeReply,
    Info,
    NavReply,
    PlanReply,
    RobotReply,
    SatelliteReply,
    WorldReport,
)

__all__ = [
    "DEFAULT_ENDPOINT",
    "DEFAULT_RETRIES",
    "DEFAULT_RETRY_DELAY",
    "DEFAULT_TIMEOUT",
    "Natmo",
]

#: The endpoint ``natmo serve`` listens on by default (``natmo::bus::DEFAULT_ENDPOINT``).
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

#: Seconds to wait for each reply: the default of ``natmo query --timeout`` and of the Rust
#: client (``natmo::bus::client::DEFAULT_TIMEOUT``).
DEFAULT_TIMEOUT = 10.0

#: How many times a query that got no reply at all (``no_reply``) is sent again.
DEFAULT_RETRIES = 3

#: Seconds before the first retry; each further retry waits twice as long as the one before
#: (0.1, 0.2, 0.4 s by default: at most 0.7 s in all).
DEFAULT_RETRY_DELAY = 0.1

Vector = Sequence[float]
R = TypeVar("R")


def _vec(v: Iterable[float]) -> List[float]:
    """A vector as a JSON-ready list of floats (numpy arrays too)."""
    return [float(x) for x in v]


def _mat(m: Iterable[Iterable[float]]) -> List[List[float]]:
    """A matrix as a JSON-ready list of rows."""
    return [_vec(row) for row in m]


def _plain(value: Any) -> Any:
    """Numpy arrays and scalars inside a request as plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and numpy scalars, without importing numpy
        return value.tolist()
    return value


def _put(r: Dict[str, Any], name: str, value: Any, conv: Callable[[Any], Any]) -> None:
    """Set ``r[name]`` unless ``value`` is ``None``: a field left out gets the service's
    default, so the client has none of its own."""
    if value is not None:
        r[name] = conv(value)


def _is_error_item(item: Any) -> bool:
    return isinstance(item, Mapping) and set(item) == {"error", "kind"}


class Natmo:
    """A client session to a natmo service (``natmo serve``, or a router in front of several).

    Use it as a context manager (or call :meth:`close`). Each method sends one JSON request
    on one Zenoh key (``docs/interface.md``) and returns the typed reply; a refusal raises
    :class:`NatmoError`. A request field left as ``None`` is not sent, so the service's
    default applies.

    Args:
        endpoint: the service's (or router's) endpoint; ``None`` keeps the endpoints of
            ``config_file``.
        config_file: an optional Zenoh JSON5 configuration (credentials, TLS, ...), read
            first; ``mode`` (client), the endpoint and multicast scouting (off) are set on
            top of it.
        timeout: seconds to wait for each reply.
        name: this client's name, sent with every query as its Zenoh attachment: the rate
            limit counts per name, and ``natmo serve --rerun`` draws each named client's
            trajectory.
        retries: how many times a query that got no reply at all is sent again (see
            :meth:`request`); 0 turns the retry off.
        retry_delay: seconds before the first retry, doubled for each further one.
        check_protocol: ask ``natmo/info`` on opening and refuse (``incompatible``) a
            service whose protocol is not :data:`~natmo_client.PROTOCOL`.

    Attributes:
        service: the ``natmo/info`` reply of the opening check (``None`` without it).
        queries: the queries sent, retries included.
        retried: how many of them were retries.
    """

    def __init__(
        self,
        endpoint: Optional[str] = DEFAULT_ENDPOINT,
        config_file: Optional[str] = None,
        timeout: float = DEFAULT_TIMEOUT,
        name: Optional[str] = None,
        *,
        retries: int = DEFAULT_RETRIES,
        retry_delay: float = DEFAULT_RETRY_DELAY,
        check_protocol: bool = True,
    ) -> None:
        if not (timeout > 0):
            raise ValueError(f"timeout must be > 0, got {timeout!r}")
        if retries < 0 or retry_delay < 0:
            raise ValueError("retries and retry_delay must be >= 0")
        self.endpoint = endpoint
        self.timeout = float(timeout)
        self.name = name
        self.retries = int(retries)
        self.retry_delay = float(retry_delay)
        self.queries = 0
        self.retried = 0
        self.service: Optional[Info] = None
        self._attachment = None if name is None else name.encode("utf-8")
        self._queriers: Dict[str, zenoh.Querier] = {}
        self._session: Optional[zenoh.Session] = None
        conf = zenoh.Config.from_file(config_file) if config_file else zenoh.Config()
        conf.insert_json5("mode", json.dumps("client"))
        if endpoint is not None:
            conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        try:
            self._session = zenoh.open(conf)
        except zenoh.ZError as e:
            raise NatmoError(f"cannot open a session to {endpoint}: {e}", "unreachable") from e
        if check_protocol:
            try:
                self.check_protocol()
            except BaseException:
                self.close()
                raise

    # -- lifetime ---------------------------------------------------------------------------

    def __enter__(self) -> "Natmo":
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Undeclare the queriers and close the session (idempotent)."""
        for q in self._queriers.values():
            try:
                q.undeclare()
            except Exception:  # the session may already be gone
                pass
        self._queriers.clear()
        if self._session is not None:
            self._session.close()
            self._session = None

    def check_protocol(self) -> Info:
        """Ask ``natmo/info`` and return it if the service speaks this client's protocol;
        raise :class:`NatmoError` (``incompatible``) otherwise."""
        info = self.info()
        check_protocol(info.protocol, PROTOCOL)
        self.service = info
        return info

    # -- transport --------------------------------------------------------------------------

    def _querier(self, key: str) -> zenoh.Querier:
        q = self._queriers.get(key)
        if q is None:
            if self._session is None:
                raise RuntimeError("the natmo session is closed")
            q = self._session.declare_querier(
                key,
                target=zenoh.QueryTarget.BEST_MATCHING,
                # Hand each reply over as it arrives rather than at the end of the query;
                # natmo sends one reply per query.
                consolidation=zenoh.ConsolidationMode.NONE,
                timeout=self.timeout,
            )
            self._queriers[key] = q
        return q

    def request(self, key: str, payload: Any = None, raw: Union[bytes, str, None] = None) -> Any:
        """Send ``payload`` (JSON-encoded; nothing when ``None``), or ``raw`` text as it is
        (a world's TOML for ``natmo/load/world/...``), on ``key``; return the decoded JSON
        reply. Raises :class:`NatmoError` on an error reply, a timeout or no reply.

        A query that gets no reply at all (``no_reply``: nothing served the key when it was
        sent, as while a service starts, a load's keys are declared or a router fails over)
        is sent again up to ``retries`` times, after ``retry_delay``, then twice that, and
        so on. Nothing else is retried: not a ``timeout`` (the service may still be
        working), not an error the service sent."""
        querier = self._querier(key)
        if raw is not None:
            body: Optional[str] = raw if isinstance(raw, str) else raw.decode("utf-8")
        else:
            body = None if payload is None else json.dumps(_plain(payload), separators=(",", ":"))
        delay = self.retry_delay
        for attempt in range(self.retries + 1):
            if attempt:
                time.sleep(delay)
                delay *= 2
                self.retried += 1
            found, value = self._once(querier, key, body)
            if found:
                return value
        tries = self.retries + 1
        raise NatmoError(
            f"nothing answered ({tries} {'query' if tries == 1 else 'queries'}; is natmo "
            f"serve running and serving this key?)", "no_reply", key)

    def _once(self, querier: zenoh.Querier, key: str, body: Optional[str]) -> "tuple[bool, Any]":
        """One query: ``(True, reply)``, ``(False, None)`` when nothing answered, or a raised
        :class:`NatmoError`."""
        self.queries += 1
        if body is None:
            replies = querier.get(attachment=self._attachment)
        else:
            replies = querier.get(payload=body, encoding=zenoh.Encoding.APPLICATION_JSON,
                                  attachment=self._attachment)
        error: Optional[NatmoError] = None
        for reply in replies:
            ok = reply.ok
            if ok is not None:
                try:
                    return True, json.loads(ok.payload.to_bytes())
                except ValueError as e:
                    raise NatmoError(f"reply is not JSON: {e}", "protocol", key) from None
            if error is None:
                error = self._reply_error(reply.err, key)
        if error is not None:
            raise error
        return False, None

    @staticmethod
    def _reply_error(err: Any, key: str) -> NatmoError:
        text = err.payload.to_bytes().decode("utf-8", "replace")
        try:
            return NatmoError.from_payload(json.loads(text), key)
        except ValueError:
            # Zenoh's own errors are plain text: "Timeout" when nothing came in time.
            kind = "timeout" if text.strip().lower() == "timeout" else "protocol"
            return NatmoError(text, kind, key)

    def _typed(self, key: str, parse: Callable[[Any], R], payload: Any = None,
               raw: Union[bytes, str, None] = None) -> R:
        reply = self.request(key, payload, raw)
        try:
            return parse(reply)
        except NatmoError as e:
            raise NatmoError(e.message, e.kind, key) from None

    def _batch(self, key: str, parse: Callable[[Any], R],
               requests: Iterable[Mapping[str, Any]]) -> List[Union[R, NatmoError]]:
        reply = self.request(key, {"batch": [dict(r) for r in requests]})
        items = reply.get("batch") if isinstance(reply, Mapping) else None
        if not isinstance(items, list):
            raise NatmoError(f"batch reply without a \"batch\" list: {reply!r:.80}",
                             "protocol", key)
        out: List[Union[R, NatmoError]] = []
        for item in items:
            if _is_error_item(item):
                out.append(NatmoError.from_payload(item, key))
            else:
                try:
                    out.append(parse(item))
                except NatmoError as e:
                    raise NatmoError(e.message, e.kind, key) from None
        return out

    # -- keys -------------------------------------------------------------------------------

    def info(self) -> Info:
        """``natmo/info``: version, protocol and the names served (worlds, robots, ...)."""
        return self._typed("natmo/info", Info.from_json)

    def world(self, name: str) -> WorldReport:
        """``natmo/world/{name}``: the world's certification report."""
        return self._typed(f"natmo/world/{name}", WorldReport.from_json)

    @staticmethod
    def nav_request(
        q: Vector,
        dq: Optional[Vector] = None,
        *,
        goal: Optional[Vector] = None,
        kp: Optional[float] = None,
        kd: Optional[float] = None,
        a_max: Optional[float] = None,
        v_max: Optional[float] = None,
        law: Optional[str] = None,
    ) -> Dict[str, Any]:
        """A ``natmo/nav`` request. Left out, ``dq`` is zero, ``goal`` the world's
        destination, ``kp``/``kd`` the tuned gains, ``a_max``/``v_max`` the world's
        ``[limits]`` and ``law`` ``"speed"`` (the service's defaults)."""
        r: Dict[str, Any] = {"q": _vec(q)}
        _put(r, "dq", dq, _vec)
        _put(r, "goal", goal, _vec)
        _put(r, "kp", kp, float)
        _put(r, "kd", kd, float)
        _put(r, "a_max", a_max, float)
        _put(r, "v_max", v_max, float)
        _put(r, "law", law, str)
        return r

    def nav(
        self,
        world: str,
        q: Vector,
        dq: Optional[Vector] = None,
        *,
        goal: Optional[Vector] = None,
        kp: Optional[float] = None,
        kd: Optional[float] = None,
        a_max: Optional[float] = None,
        v_max: Optional[float] = None,
        law: Optional[str] = None,
    ) -> NavReply:
        """``natmo/nav/{world}``: φ, its gradient and the command ``u`` at ``q`` (and ``dq``);
        the arguments as in :meth:`nav_request`. A ``q`` outside free space is a
        ``bad_request``."""
        req = self.nav_request(q, dq, goal=goal, kp=kp, kd=kd, a_max=a_max, v_max=v_max,
                               law=law)
        return self._typed(f"natmo/nav/{world}", NavReply.from_json, req)

    def nav_batch(self, world: str,
                  requests: Iterable[Mapping[str, Any]]) -> List[Union[NavReply, NatmoError]]:
        """Several ``natmo/nav`` requests (see :meth:`nav_request`) in one query: the replies
        in order, a failed item as a :class:`NatmoError` in its place (returned, not
        raised)."""
        return self._batch(f"natmo/nav/{world}", NavReply.from_json, requests)

    @staticmethod
    def arm_request(
        q: Vector,
        dq: Optional[Vector] = None,
        target: Optional[Vector] = None,
        *,
        world: Optional[str] = None,
        kp: Optional[float] = None,
        kd: Optional[float] = None,
        gravity: bool = False,
    ) -> Dict[str, Any]:
        """A ``natmo/arm`` request: ``q``, ``dq`` (default zeros), the Hooke ``target`` (m,
        base frame) or a served ``world`` (one of them is required), ``kp``/``kd`` (default:
        the robot's gains) and ``gravity`` (add the gravity torque; off by default, as in
        the service)."""
        r: Dict[str, Any] = {"q": _vec(q)}
        _put(r, "dq", dq, _vec)
        _put(r, "target", target, _vec)
        _put(r, "world", world, str)
        _put(r, "kp", kp, float)
        _put(r, "kd", kd, float)
        if gravity:
            r["gravity"] = True
        return r

    def arm(
        self,
        robot: str,
        q: Vector,
        dq: Optional[Vector] = None,
        target: Optional[Vector] = None,
        *,
        world: Optional[str] = None,
        kp: Optional[float] = None,
        kd: Optional[float] = None,
        gravity: bool = False,
    ) -> ArmReply:
        """``natmo/arm/{robot}``: the torques ``-kp*grad - kd*dq`` (plus the gravity torque
        with ``gravity=True``); the arguments as in :meth:`arm_request`. Joints are in the
        order of :meth:`robot`'s ``joints``."""
        req = self.arm_request(q, dq, target, world=world, kp=kp, kd=kd, gravity=gravity)
        return self._typed(f"natmo/arm/{robot}", ArmReply.from_json, req)

    def arm_batch(self, robot: str,
                  requests: Iterable[Mapping[str, Any]]) -> List[Union[ArmReply, NatmoError]]:
        """Several ``natmo/arm`` requests (see :meth:`arm_request`) in one query; failed
        items are returned as :class:`NatmoError`."""
        return self._batch(f"natmo/arm/{robot}", ArmReply.from_json, requests)

    def robot(self, name: str, q: Optional[Vector] = None) -> RobotReply:
        """``natmo/robot/{name}``: joints, link poses, end effector, Jacobian and gravity
        torque at ``q`` (default zeros)."""
        req: Dict[str, Any] = {}
        _put(req, "q", q, _vec)
        return self._typed(f"natmo/robot/{name}", RobotReply.from_json, req)

    def satellite(self, name: str) -> SatelliteReply:
        """``natmo/satellite/{name}``: inertia, potential, damping, stiffness and warp."""
        return self._typed(f"natmo/satellite/{name}", SatelliteReply.from_json)

    @staticmethod
    def attitude_request(
        *,
        omega: Vector,
        R: Optional[Sequence[Vector]] = None,
        quat: Optional[Vector] = None,
        t: Optional[float] = None,
        reference: Optional[Mapping[str, Any]] = None,
    ) -> Dict[str, Any]:
        """A ``natmo/attitude`` request: the body rate ``omega`` (rad/s, required, as in the
        service) and exactly one of ``R`` (3x3 rows, body to world) and ``quat``
        (``[w, x, y, z]``); left out, ``t`` is 0 and ``reference`` the constant identity."""
        if (R is None) == (quat is None):
            raise ValueError("give exactly one of R and quat")
        r: Dict[str, Any] = {"omega": _vec(omega)}
        _put(r, "R", R, _mat)
        _put(r, "quat", quat, _vec)
        _put(r, "t", t, float)
        _put(r, "reference", reference, _plain)
        return r

    def attitude(
        self,
        satellite: str,
        *,
        omega: Vector,
        R: Optional[Sequence[Vector]] = None,
        quat: Optional[Vector] = None,
        t: Optional[float] = None,
        reference: Optional[Mapping[str, Any]] = None,
    ) -> AttitudeReply:
        """``natmo/attitude/{satellite}``: the tracking torque and its errors; the arguments
        as in :meth:`attitude_request`."""
        req = self.attitude_request(omega=omega, R=R, quat=quat, t=t, reference=reference)
        return self._typed(f"natmo/attitude/{satellite}", AttitudeReply.from_json, req)

    def attitude_batch(
        self, satellite: str, requests: Iterable[Mapping[str, Any]]
    ) -> List[Union[AttitudeReply, NatmoError]]:
        """Several ``natmo/attitude`` requests (see :meth:`attitude_request`) in one query;
        failed items are returned as :class:`NatmoError`."""
        return self._batch(f"natmo/attitude/{satellite}", AttitudeReply.from_json, requests)

    def plan(
        self,
        planner: str,
        world: str,
        start: Vector,
        *,
        goal: Optional[Vector] = None,
        time_limit_s: Optional[float] = None,
        seed: Optional[int] = None,
    ) -> PlanReply:
        """``natmo/plan/{planner}/{world}``: a path from ``start``; left out, ``goal`` is the
        world's destination, ``time_limit_s`` 5 and ``seed`` 0 (the service's defaults)."""
        req: Dict[str, Any] = {"start": _vec(start)}
        _put(req, "goal", goal, _vec)
        _put(req, "time_limit_s", time_limit_s, float)
        _put(req, "seed", seed, int)
        return self._typed(f"natmo/plan/{planner}/{world}", PlanReply.from_json, req)

    def load_world(self, name: str, toml_text: str) -> WorldReport:
        """``natmo/load/world/{name}``: serve a world file's text once certified (the service
        must run with ``--allow-load``); returns the new world's report."""
        return self._typed(f"natmo/load/world/{name}", WorldReport.from_json, raw=toml_text)

    def load_robot(self, name: str, urdf: str, arm: Optional[str] = None) -> RobotReply:
        """``natmo/load/robot/{name}``: serve a URDF (primitive collision shapes only), with
        optional ``.arm.toml`` text; returns its ``natmo/robot/{name}`` reply at ``q = 0``."""
        body: Dict[str, Any] = {"urdf": urdf}
        _put(body, "arm", arm, str)
        return self._typed(f"natmo/load/robot/{name}", RobotReply.from_json, body)
