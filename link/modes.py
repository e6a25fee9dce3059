"""ArduPilot's custom flight-mode numbers, per airframe kind.

A mode change (MAV_CMD_DO_SET_MODE) carries a custom mode number whose meaning depends on the
firmware: GUIDED is 15 on ArduPlane but 4 on ArduCopter (where 15 is AUTOTUNE), and 4 on
ArduPlane is ACRO. The number is therefore chosen from the configured airframe's ``kind``
("fixed_wing" or "multirotor"), never guessed from whether a HEARTBEAT has arrived.
"""

from __future__ import annotations

from .errors import LinkError

#: ArduPlane custom mode numbers (ArduPilot sources, ``Plane::Mode::Number``).
PLANE_MODES = {
    "MANUAL": 0,
    "CIRCLE": 1,
    "STABILIZE": 2,
    "ACRO": 4,
    "FBWA": 5,
    "CRUISE": 7,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "GUIDED": 15,
}
#: ArduCopter custom mode numbers (ArduPilot sources, ``Mode::Number``).
COPTER_MODES = {"STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6}

_TABLES = {"fixed_wing": PLANE_MODES, "multirotor": COPTER_MODES}


def modes_of(kind: str) -> dict[str, int]:
    """The custom mode table of an airframe kind.

    :param kind: the airframe kind, "fixed_wing" (ArduPlane) or "multirotor" (ArduCopter).
    :returns: mode name → custom mode number.
    :raises LinkError: for any other kind.
    """
    try:
        return _TABLES[kind]
    except KeyError:
        raise LinkError(f"airframe kind {kind!r}: expected 'fixed_wing' or 'multirotor'") from None


def guided_mode(kind: str) -> int:
    """GUIDED's custom mode number for an airframe kind (15 on Plane, 4 on Copter).

    :param kind: "fixed_wing" or "multirotor".
    :returns: the custom mode number.
    """
    return modes_of(kind)["GUIDED"]


def auto_mode(kind: str) -> int:
    """AUTO's custom mode number for an airframe kind (10 on Plane, 3 on Copter).

    :param kind: "fixed_wing" or "multirotor".
    :returns: the custom mode number.
    """
    return modes_of(kind)["AUTO"]


def kind_of(fixed_wing: bool) -> str:
    """The airframe kind named by a fixed-wing flag (as a HEARTBEAT's MAV_TYPE gives it).

    :param fixed_wing: True for a fixed wing, False for a multirotor.
    :returns: "fixed_wing" or "multirotor".
    """
    return "fixed_wing" if fixed_wing else "multirotor"
