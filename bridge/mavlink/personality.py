"""What a ground station reads from the heartbeat: the autopilot type, how the flight mode is
encoded in ``custom_mode`` and the mode names, as ArduCopter and PX4 give them.

Sources: ArduCopter's ``Copter::Mode::Number`` (ArduCopter/mode.h) and pymavlink's
``mode_mapping_acm``; PX4's ``px4_custom_mode.h`` (main mode in bits 16-23, sub mode in bits
24-31 of ``custom_mode``) and pymavlink's ``mode_mapping_px4``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from pymavlink.dialects.v20 import ardupilotmega as mavlink


class Behaviour(Enum):
    """What the built-in vehicle does in a mode (the guidance's states)."""

    HOLD = "hold"  # hold the position (ArduCopter LOITER/BRAKE/POSHOLD, PX4 HOLD/POSCTL)
    GUIDED = "guided"  # follow position and velocity setpoints (GUIDED, OFFBOARD)
    TAKEOFF = "takeoff"
    LAND = "land"
    RTL = "rtl"
    MISSION = "mission"  # AUTO / MISSION


@dataclass(frozen=True)
class Personality:
    name: str
    autopilot: int  # MAV_AUTOPILOT_*
    modes: dict[str, tuple[int, Behaviour]]  # mode name -> custom_mode, behaviour
    initial_mode: str
    # the mode each behaviour shows when the vehicle enters it by itself (take-off, failsafe)
    shown: dict[Behaviour, str]
    # the firmware whose answers it follows, as AUTOPILOT_VERSION's flight_sw_version reports
    # it (major, minor, patch): ground stations pick features by it
    version: tuple[int, int, int]

    def flight_sw_version(self) -> int:
        """MAVLink's encoding: major, minor, patch, then the release type (255: official)."""
        major, minor, patch = self.version
        return (major << 24) | (minor << 16) | (patch << 8) | 255

    def mode_name(self, custom_mode: int) -> str | None:
        for name, (code, _) in self.modes.items():
            if code == custom_mode:
                return name
        return None


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


ARDUCOPTER = Personality(
    name="arducopter",
    autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes={
        # no radio in the loop: the pilot modes hold the position, as with centred sticks
        "STABILIZE": (0, Behaviour.HOLD),
        "ALT_HOLD": (2, Behaviour.HOLD),
        "AUTO": (3, Behaviour.MISSION),
        "GUIDED": (4, Behaviour.GUIDED),
        "LOITER": (5, Behaviour.HOLD),
        "RTL": (6, Behaviour.RTL),
        "LAND": (9, Behaviour.LAND),
        "POSHOLD": (16, Behaviour.HOLD),
        "BRAKE": (17, Behaviour.HOLD),
        # attitude and thrust setpoints without a position estimate (SET_ATTITUDE_TARGET only;
        # ArduCopter's mode 20, pymavlink's mode_mapping_acm)
        "GUIDED_NOGPS": (20, Behaviour.GUIDED),
    },
    initial_mode="STABILIZE",
    version=(4, 5, 7),  # ArduCopter 4.5.7, the stable release its mode numbers are taken from
    shown={
        Behaviour.HOLD: "LOITER",
        Behaviour.GUIDED: "GUIDED",
        Behaviour.TAKEOFF: "GUIDED",  # ArduCopter takes off in GUIDED (or AUTO)
        Behaviour.LAND: "LAND",
        Behaviour.RTL: "RTL",
        Behaviour.MISSION: "AUTO",
    },
)

PX4 = Personality(
    name="px4",
    autopilot=mavlink.MAV_AUTOPILOT_PX4,
    modes={
        "MANUAL": (_px4(1), Behaviour.HOLD),
        "ALTCTL": (_px4(2), Behaviour.HOLD),
        "POSCTL": (_px4(3), Behaviour.HOLD),
        "AUTO_READY": (_px4(4, 1), Behaviour.HOLD),
        "AUTO_TAKEOFF": (_px4(4, 2), Behaviour.TAKEOFF),
        "AUTO_LOITER": (_px4(4, 3), Behaviour.HOLD),
        "AUTO_MISSION": (_px4(4, 4), Behaviour.MISSION),
        "AUTO_RTL": (_px4(4, 5), Behaviour.RTL),
        "AUTO_LAND": (_px4(4, 6), Behaviour.LAND),
        "OFFBOARD": (_px4(6), Behaviour.GUIDED),
        "STABILIZED": (_px4(7), Behaviour.HOLD),
    },
    initial_mode="AUTO_LOITER",
    version=(1, 15, 4),  # PX4 v1.15.4, the stable release its mode encoding is taken from
    shown={
        Behaviour.HOLD: "AUTO_LOITER",
        Behaviour.GUIDED: "OFFBOARD",
        Behaviour.TAKEOFF: "AUTO_TAKEOFF",
        Behaviour.LAND: "AUTO_LAND",
        Behaviour.RTL: "AUTO_RTL",
        Behaviour.MISSION: "AUTO_MISSION",
    },
)

PERSONALITIES = {p.name: p for p in (ARDUCOPTER, PX4)}
