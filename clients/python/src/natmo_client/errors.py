"""The one exception the client raises, :class:`NatmoError`."""

from __future__ import annotations

from typing import Any, Mapping, Optional

__all__ = ["CLIENT_KINDS", "SERVICE_KINDS", "NatmoError"]

#: The error kinds natmo sends (``docs/interface.md``, "Errors").
SERVICE_KINDS = ("bad_request", "not_found", "infeasible", "internal")

#: The error kinds the client adds: ``timeout`` (no answer within the timeout), ``no_reply``
#: (nothing serves the key, after the retries), ``protocol`` (an answer that is not the JSON
#: natmo sends), ``unreachable`` (the session could not be opened) and ``incompatible`` (the
#: service speaks another protocol than this client).
CLIENT_KINDS = ("timeout", "no_reply", "protocol", "unreachable", "incompatible")


class NatmoError(Exception):
    """A request that natmo, the bus or the client refused.

    Attributes:
        kind: one of :data:`SERVICE_KINDS` as sent by natmo, or of :data:`CLIENT_KINDS`.
        message: the one-line reason.
        key: the key asked, when there was one.
    """

    def __init__(self, message: str, kind: str, key: Optional[str] = None) -> None:
        super().__init__(f"{key}: {message} ({kind})" if key else f"{message} ({kind})")
        self.message = message
        self.kind = kind
        self.key = key

    def __repr__(self) -> str:
        return f"NatmoError({self.message!r}, kind={self.kind!r}, key={self.key!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, NatmoError):
            return NotImplemented
        return (self.message, self.kind, self.key) == (other.message, other.kind, other.key)

    def __hash__(self) -> int:
        return hash((self.message, self.kind, self.key))

    @classmethod
    def from_payload(cls, payload: Any, key: Optional[str] = None) -> "NatmoError":
        """The error of a ``{"error", "kind"}`` object (an error reply or a batch item)."""
        if isinstance(payload, Mapping) and isinstance(payload.get("error"), str):
            return cls(payload["error"], str(payload.get("kind", "internal")), key)
        return cls(f"unexpected error payload {payload!r}", "protocol", key)
