"""The protocol number this client speaks, and the check of a service's.

``natmo/info`` carries ``"protocol"``, one integer. The service raises it only for a change
that breaks a client written for the previous number (``docs/interface.md``, "Protocol
version"); additions keep it. So the rule for a client is equality: it talks to a service
of its own number and refuses any other, and it ignores reply fields it does not know.
"""

from __future__ import annotations

from typing import Any

from .errors import NatmoError

__all__ = ["PROTOCOL", "check_protocol"]

#: The protocol this client is written for.
PROTOCOL = 1


def check_protocol(served: Any, supported: int = PROTOCOL) -> int:
    """Return ``served`` (the ``protocol`` of a ``natmo/info`` reply, ``None`` when the reply
    has none) if a client of protocol ``supported`` may talk to that service; otherwise raise
    :class:`NatmoError` of kind ``incompatible`` (another number, or none: a natmo from
    before protocol numbers) or ``protocol`` (not an integer)."""
    if served is None:
        raise NatmoError(
            f"the service sends no protocol number (a natmo older than protocol 1); this "
            f"client speaks protocol {supported}: upgrade natmo",
            "incompatible",
            "natmo/info",
        )
    if isinstance(served, bool) or not isinstance(served, int):
        raise NatmoError(f"\"protocol\" is not an integer: {served!r}", "protocol", "natmo/info")
    if served != supported:
        newer = "upgrade natmo-client" if served > supported else "upgrade natmo"
        raise NatmoError(
            f"the service speaks protocol {served}, this client protocol {supported}: "
            f"{newer} (or use the client released with that natmo)",
            "incompatible",
            "natmo/info",
        )
    return served
