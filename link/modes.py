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
    "TRAINING": 3,
    "ACRO": 4,
    "FBWA": 5,
    "FBWB": 6,
    "CRUISE": 7,
    "AUTOTUNE": 8,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "TAKEOFF": 13,
    "AVOID_ADSB": 14,
    "GUIDED": 15,
    "INITIALISING": 16,
    "QSTABILIZE": 17,
    "QHOVER": 18,
    "QLOITER": 19,
    "QLAND": 20,
    "QRTL": 21,
    "QAUTOTUNE": 22,
    "QACRO": 23,
    "THERMAL": 24,
}
#: ArduCopter custom mode numbers (ArduPilot sources, ``Mode::Number``).
COPTER_MODES = {
    "STABILIZE": 0,
    "ACRO": 1,
    "ALT_HOLD": 2,
    "AUTO": 3,
    "GUIDED": 4,
    "LOITER": 5,
    "RTL": 6,
    "CIRCLE": 7,
    "LAND": 9,
    "DRIFT": 11,
    "SPORT": 13,
    "FLIP": 14,
    "AUTOTUNE": 15,
    "POSHOLD": 16,
    "BRAKE": 17,
    "SMART_RTL": 21,
    "FLOWHOLD": 22,
    "ZIGZAG": 24,
    "SYSTEMID": 25,
    "TURTLE": 28,
}

#: The modes in which the pilot's sticks fly the vehicle (ArduPilot's manual and assisted
#: modes): the advisor does not take such a vehicle away from its pilot unless configured to.
PILOT_MODES = {
    "fixed_wing": frozenset(
        {"MANUAL", "STABILIZE", "TRAINING", "ACRO", "FBWA", "FBWB", "CRUISE", "AUTOTUNE"}
        | {"QSTABILIZE", "QHOVER", "QLOITER", "QAUTOTUNE", "QACRO"}
    ),
    "multirotor": frozenset(
        {"STABILIZE", "ACRO", "ALT_HOLD", "LOITER", "DRIFT", "SPORT", "FLIP", "AUTOTUNE"}
        | {"POSHOLD", "FLOWHOLD", "ZIGZAG", "SYSTEMID", "TURTLE"}
    ),
}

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


def mode_name(kind: str, custom_mode: int) -> str:
    """The name of a custom mode number on an airframe kind, or ``MODE n`` when unknown.

    :param kind: "fixed_wing" or "multirotor".
    :param custom_mode: the HEARTBEAT's custom mode number.
    :returns: the mode's name.
    """
    names = {n: k for k, n in modes_of(kind).items()}
    return names.get(custom_mode, f"MODE {custom_mode}")


def pilot_owned(kind: str, custom_mode: int) -> bool:
    """True when the mode is one the pilot flies (``PILOT_MODES``).

    :param kind: "fixed_wing" or "multirotor".
    :param custom_mode: the HEARTBEAT's custom mode number.
    """
    return mode_name(kind, custom_mode) in PILOT_MODES[kind]
