"""A small Python client for a running ``natmo serve``.

Every call sends one JSON request on one Zenoh key and returns the decoded JSON reply
(``docs/interface.md`` lists the keys, requests and replies)::

    from natmo_client import Natmo, NatmoError

    with Natmo("tcp/127.0.0.1:7447") as bus:
        print(bus.info()["worlds"])
        r = bus.nav("star_boxes", [6.0, 6.0])       # {"phi", "grad", "u", "energy", "free"}
        try:
            bus.nav("star_boxes", [-0.3, -0.8])     # inside an obstacle
        except NatmoError as e:
            print(e.kind, e.message)                # bad_request ...

The session is a Zenoh *client* session connected to one endpoint (multicast scouting off),
so nothing is discovered on the local network. One querier is declared per key on first
use and kept, which saves the per-query declaration work of ``Session.get``.

Vectors may be lists, tuples or numpy arrays; they are sent as JSON arrays of floats.
"""

from __future__ import annotations

import json
from typing import Any, Iterable, Mapping, Sequence

import zenoh

__all__ = ["DEFAULT_ENDPOINT", "Natmo", "NatmoError"]

#: The endpoint ``natmo serve`` listens on by default.
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

#: The error kinds natmo sends; the client adds ``timeout``, ``no_reply``, ``protocol`` and
#: ``unreachable``.
SERVICE_KINDS = ("bad_request", "not_found", "infeasible", "internal")

Vector = Sequence[float]


class NatmoError(Exception):
    """A request that natmo (or the bus) refused.

    Attributes:
        kind: ``bad_request``, ``not_found``, ``infeasible`` or ``internal`` as sent by natmo;
            ``timeout`` (no answer within the client's timeout), ``no_reply`` (nothing serves
            the key), ``protocol`` (an answer that is not natmo's JSON) or ``unreachable``
            (the session could not be opened) from the client.
        message: natmo's one-line reason.
        key: the key asked, when known.
    """

    def __init__(self, message: str, kind: str, key: str | None = None) -> None:
        super().__init__(f"{key}: {message} ({kind})" if key else f"{message} ({kind})")
        self.message = message
        self.kind = kind
        self.key = key

    @classmethod
    def from_payload(cls, payload: Any, key: str | None = None) -> "NatmoError":
        """The error of a ``{"error", "kind"}`` object (a reply error or a batch item)."""
        if isinstance(payload, Mapping) and "error" in payload:
            return cls(str(payload["error"]), str(payload.get("kind", "internal")), key)
        return cls(f"unexpected error payload {payload!r}", "protocol", key)


def _vec(v: Iterable[float]) -> list[float]:
    """A vector as a JSON-ready list of floats (accepts numpy arrays)."""
    return [float(x) for x in v]


def _mat(m: Iterable[Iterable[float]]) -> list[list[float]]:
    """A matrix as a JSON-ready list of rows."""
    return [_vec(row) for row in m]


def _plain(value: Any) -> Any:
    """Turn numpy arrays and scalars inside a request into plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and numpy scalars
        return value.tolist()
    return value


def _is_error_item(item: Any) -> bool:
    return isinstance(item, Mapping) and set(item) == {"error", "kind"}


class Natmo:
    """A client session to one natmo service.

    Use it as a context manager (or call :meth:`close`). ``queries`` counts the requests sent,
    which the example scripts report.

    Args:
        endpoint: the service's endpoint, e.g. ``tcp/127.0.0.1:7447`` (``None`` keeps the
            endpoints of ``config_file``).
        config_file: an optional Zenoh JSON5 configuration (credentials, TLS, ...). It is read
            first; ``mode``, the endpoint and scouting are then set on top of it.
        timeout: seconds to wait for each reply.
        name: a name for this client, sent with every query as its Zenoh attachment; the
            service draws each named client's trajectory in Rerun (``natmo serve --rerun``).
    """

    def __init__(
        self,
        endpoint: str | None = DEFAULT_ENDPOINT,
        config_file: str | None = None,
        timeout: float = 10.0,
        name: str | None = None,
    ) -> None:
        conf = zenoh.Config.from_file(config_file) if config_file else zenoh.Config()
        conf.insert_json5("mode", json.dumps("client"))
        if endpoint is not None:
            conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        self.endpoint = endpoint
        self.timeout = float(timeout)
        self.name = name
        self._attachment = None if name is None else name.encode("utf-8")
        self.queries = 0
        self._queriers: dict[str, zenoh.Querier] = {}
        try:
            self._session: zenoh.Session | None = zenoh.open(conf)
        except zenoh.ZError as e:
            raise NatmoError(f"cannot open a session to {endpoint}: {e}", "unreachable") from e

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

    # -- transport --------------------------------------------------------------------------

    def _querier(self, key: str) -> zenoh.Querier:
        q = self._queriers.get(key)
        if q is None:
            if self._session is None:
                raise RuntimeError("the natmo session is closed")
            q = self._session.declare_querier(
                key,
                target=zenoh.QueryTarget.BEST_MATCHING,
                # Forward the reply as soon as it arrives instead of holding it until the
                # final message; natmo sends exactly one reply per query.
                consolidation=zenoh.ConsolidationMode.NONE,
                timeout=self.timeout,
            )
            self._queriers[key] = q
        return q

    def request(self, key: str, payload: Any = None, raw: bytes | str | None = None) -> Any:
        """Send ``payload`` (JSON-encoded; nothing when ``None``), or ``raw`` text as it is
        (a world's TOML for ``natmo/load/world/...``), on ``key`` and return the decoded
        reply. Raises :class:`NatmoError` on an error reply, a timeout or no reply."""
        querier = self._querier(key)
        if raw is not None:
            body = raw if isinstance(raw, str) else raw.decode("utf-8")
        else:
            body = None if payload is None else json.dumps(_plain(payload), separators=(",", ":"))
        self.queries += 1
        if body is None:
            replies = querier.get(attachment=self._attachment)
        else:
            replies = querier.get(payload=body, encoding=zenoh.Encoding.APPLICATION_JSON,
                                  attachment=self._attachment)
        error: NatmoError | None = None
        for reply in replies:
            ok = reply.ok
            if ok is not None:
                try:
                    return json.loads(ok.payload.to_bytes())
                except ValueError as e:
                    raise NatmoError(f"reply is not JSON: {e}", "protocol", key) from None
            if error is None:
                error = self._reply_error(reply.err, key)
        if error is not None:
            raise error
        raise NatmoError("nothing answered (is natmo serve running and serving it?)",
                         "no_reply", key)

    @staticmethod
    def _reply_error(err: Any, key: str) -> NatmoError:
        text = err.payload.to_bytes().decode("utf-8", "replace")
        try:
            return NatmoError.from_payload(json.loads(text), key)
        except ValueError:
            # Zenoh's own errors are plain text: "Timeout" when nothing came in time.
            kind = "timeout" if text.strip().lower() == "timeout" else "protocol"
            return NatmoError(text, kind, key)

    def _batch(self, key: str, requests: Iterable[Mapping[str, Any]]) -> list[Any]:
        reply = self.request(key, {"batch": [dict(r) for r in requests]})
        items = reply.get("batch") if isinstance(reply, Mapping) else None
        if not isinstance(items, list):
            raise NatmoError(f"batch reply without a \"batch\" list: {reply!r}", "protocol", key)
        return [NatmoError.from_payload(i, key) if _is_error_item(i) else i for i in items]

    # -- keys -------------------------------------------------------------------------------

    def load_world(self, name: str, toml_text: str) -> dict[str, Any]:
        """``natmo/load/world/{name}``: serve a world file's text once certified (the service
        must run with ``--allow-load``); returns what ``natmo/world/{name}`` replies."""
        return self.request(f"natmo/load/world/{name}", raw=toml_text)

    def load_robot(self, name: str, urdf: str, arm: str | None = None) -> dict[str, Any]:
        """``natmo/load/robot/{name}``: serve a URDF (primitive collision shapes only), with
        optional ``.arm.toml`` text; returns what ``natmo/robot/{name}`` replies."""
        body: dict[str, Any] = {"urdf": urdf}
        if arm is not None:
            body["arm"] = arm
        return self.request(f"natmo/load/robot/{name}", body)

    def info(self) -> dict[str, Any]:
        """``natmo/info``: version and the names served (worlds, robots, satellites, ...)."""
        return self.request("natmo/info")

    def world(self, name: str) -> dict[str, Any]:
        """``natmo/world/{name}``: the world's certification report (``destination``, ``kp``,
        ``kd``, ``critical_points``, ``obstacles``, ...)."""
        return self.request(f"natmo/world/{name}")

    @staticmethod
    def nav_request(q: Vector, dq: Vector | None = None, **extra: Any) -> dict[str, Any]:
        """A ``natmo/nav`` request: ``q``, optional ``dq`` and any of ``goal``, ``kp``,
        ``kd``, ``a_max``, ``v_max``."""
        r: dict[str, Any] = {"q": _vec(q)}
        if dq is not None:
            r["dq"] = _vec(dq)
        r.update({k: _plain(v) for k, v in extra.items() if v is not None})
        return r

    def nav(self, world: str, q: Vector, dq: Vector | None = None, **extra: Any) -> dict[str, Any]:
        """``natmo/nav/{world}``: ``{"phi", "grad", "u", "energy", "free"}`` at ``q`` (and
        ``dq``, default zero) with ``u = -kp*grad - kd*dq``. ``extra`` takes ``goal``,
        ``kp``, ``kd``, ``a_max`` and ``v_max``. A ``q`` outside free space is a
        ``bad_request``."""
        return self.request(f"natmo/nav/{world}", self.nav_request(q, dq, **extra))

    def nav_batch(self, world: str, requests: Iterable[Mapping[str, Any]]) -> list[Any]:
        """Several ``natmo/nav`` requests in one query (see :meth:`nav_request`). Returns the
        replies in order; an item that failed is a :class:`NatmoError` (returned, not
        raised)."""
        return self._batch(f"natmo/nav/{world}", requests)

    @staticmethod
    def arm_request(
        q: Vector,
        dq: Vector | None = None,
        target: Vector | None = None,
        gravity: bool = True,
        **extra: Any,
    ) -> dict[str, Any]:
        """A ``natmo/arm`` request: ``q``, optional ``dq``, the Hooke ``target`` (m, base
        frame) and ``gravity``; ``extra`` takes ``world``, ``kp`` and ``kd``."""
        r: dict[str, Any] = {"q": _vec(q), "gravity": bool(gravity)}
        if dq is not None:
            r["dq"] = _vec(dq)
        if target is not None:
            r["target"] = _vec(target)
        r.update({k: _plain(v) for k, v in extra.items() if v is not None})
        return r

    def arm(
        self,
        robot: str,
        q: Vector,
        dq: Vector | None = None,
        target: Vector | None = None,
        gravity: bool = True,
        **extra: Any,
    ) -> dict[str, Any]:
        """``natmo/arm/{robot}``: ``{"tau", "phi", "grad", "ee"}``, the joint torques
        ``-kp*grad - kd*dq`` plus, with ``gravity`` (the default here; natmo's default is
        off), the torques that hold ``q`` against gravity. Joints are in the order of
        :meth:`robot`'s ``joints``."""
        return self.request(f"natmo/arm/{robot}",
                            self.arm_request(q, dq, target, gravity, **extra))

    def arm_batch(self, robot: str, requests: Iterable[Mapping[str, Any]]) -> list[Any]:
        """Several ``natmo/arm`` requests in one query (see :meth:`arm_request`); failed items
        are returned as :class:`NatmoError`."""
        return self._batch(f"natmo/arm/{robot}", requests)

    def robot(self, name: str, q: Vector | None = None) -> dict[str, Any]:
        """``natmo/robot/{name}``: ``{"robot", "joints", "links", "ee", "ee_xyz",
        "jacobian", "gravity"}`` at ``q`` (default zeros)."""
        return self.request(f"natmo/robot/{name}", {} if q is None else {"q": _vec(q)})

    def satellite(self, name: str) -> dict[str, Any]:
        """``natmo/satellite/{name}``: ``{"name", "inertia", "potential", "damping",
        "stiffness", "warp"}``."""
        return self.request(f"natmo/satellite/{name}")

    @staticmethod
    def attitude_request(
        R: Sequence[Vector] | None = None,
        quat: Vector | None = None,
        omega: Vector = (0.0, 0.0, 0.0),
        t: float | None = None,
        reference: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """A ``natmo/attitude`` request; exactly one of ``R`` (3x3, rows, body to world) and
        ``quat`` (``[w, x, y, z]``, unit) is given."""
        if (R is None) == (quat is None):
            raise ValueError("give exactly one of R and quat")
        r: dict[str, Any] = {"omega": _vec(omega)}
        if R is not None:
            r["R"] = _mat(R)
        else:
            r["quat"] = _vec(quat)  # type: ignore[arg-type]
        if t is not None:
            r["t"] = float(t)
        if reference is not None:
            r["reference"] = _plain(reference)
        return r

    def attitude(
        self,
        satellite: str,
        R: Sequence[Vector] | None = None,
        quat: Vector | None = None,
        omega: Vector = (0.0, 0.0, 0.0),
        t: float | None = None,
        reference: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """``natmo/attitude/{satellite}``: ``{"torque", "phi", "E", "e", "energy"}`` for the
        attitude (``R`` or ``quat``), body rate ``omega`` (rad/s), time ``t`` and
        ``reference`` (default: constant identity)."""
        return self.request(f"natmo/attitude/{satellite}",
                            self.attitude_request(R, quat, omega, t, reference))

    def attitude_batch(self, satellite: str, requests: Iterable[Mapping[str, Any]]) -> list[Any]:
        """Several ``natmo/attitude`` requests in one query (see :meth:`attitude_request`);
        failed items are returned as :class:`NatmoError`."""
        return self._batch(f"natmo/attitude/{satellite}", requests)
