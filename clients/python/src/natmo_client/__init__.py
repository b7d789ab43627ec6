"""A typed Python client for a running ``natmo serve``, over Zenoh.

::

    from natmo_client import Natmo, NatmoError

    with Natmo("tcp/127.0.0.1:7447") as bus:        # checks the service's protocol
        print(bus.service.worlds)
        r = bus.nav("star_boxes", [6.0, 6.0])       # NavReply(phi=..., grad=..., u=...)
        try:
            bus.nav("star_boxes", [-0.3, -0.8])     # inside an obstacle
        except NatmoError as e:
            print(e.kind, e.message)                # bad_request ...

The keys, requests and replies are those of natmo's ``docs/interface.md``.
"""

from .client import (
    DEFAULT_ENDPOINT,
    DEFAULT_RETRIES,
    DEFAULT_RETRY_DELAY,
    DEFAULT_TIMEOUT,
    Natmo,
)
from .errors import CLIENT_KINDS, SERVICE_KINDS, NatmoError
from .protocol import PROTOCOL, check_protocol
from .replies import (
    ArmReply,
    AttitudeReply,
    Boundary,
    CriticalPoint,
    Gains,
    Info,
    Joint,
    LinkPose,
    NavReply,
    PlanReply,
    RobotReply,
    SatelliteReply,
    WorldReport,
)

__version__ = "0.1.0"

__all__ = [
    "CLIENT_KINDS",
    "DEFAULT_ENDPOINT",
    "DEFAULT_RETRIES",
    "DEFAULT_RETRY_DELAY",
    "DEFAULT_TIMEOUT",
    "PROTOCOL",
    "SERVICE_KINDS",
    "ArmReply",
    "AttitudeReply",
    "Boundary",
    "CriticalPoint",
    "Gains",
    "Info",
    "Joint",
    "LinkPose",
    "Natmo",
    "NatmoError",
    "NavReply",
    "PlanReply",
    "RobotReply",
    "SatelliteReply",
    "WorldReport",
    "check_protocol",
]
