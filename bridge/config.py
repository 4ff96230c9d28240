"""The typed model of the bridge's configuration (``configs/sitl.yaml``): the MAVLink vehicle's
links, streams, guidance, failsafes, pre-arm checks and signing."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from bridge import natnet

PosFloat = Annotated[float, Field(gt=0.0)]
NonNegFloat = Annotated[float, Field(ge=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LinksConfig(_Strict):
    system_id: Annotated[int, Field(ge=1, le=255)]
    component_id: Annotated[int, Field(ge=1, le=255)]
    urls: Annotated[list[str], Field(min_length=1)]
    poll_hz: PosFloat  # how often the links are read
    heartbeat_hz: PosFloat
    streams_hz: dict[str, NonNegFloat]  # message name -> rate (0: off until asked)


class HomeConfig(_Strict):
    latitude_deg: Annotated[float, Field(ge=-90.0, le=90.0)]
    longitude_deg: Annotated[float, Field(ge=-180.0, le=180.0)]
    altitude_amsl_m: Annotated[float, Field(ge=-500.0, le=9000.0)]


class GuidanceConfig(_Strict):
    speed_xy_mps: PosFloat  # towards a position target
    max_speed_xy_mps: PosFloat  # any command
    accel_xy_mps2: PosFloat
    accel_z_mps2: PosFloat
    climb_mps: PosFloat
    descent_mps: PosFloat
    land_mps: PosFloat
    takeoff_alt_m: PosFloat
    rtl_alt_m: NonNegFloat
    acceptance_radius_m: PosFloat
    arrived_speed_mps: PosFloat
    walk_band_m: PosFloat  # the hip this close to the ride height: the feet are down
    land_detect_s: NonNegFloat
    disarm_after_land_s: NonNegFloat


class FailsafeConfig(_Strict):
    gcs_timeout_s: PosFloat  # no ground-station heartbeat: hold
    gcs_land_after_s: NonNegFloat  # ... then land this much later
    setpoint_timeout_s: PosFloat  # no offboard / guided setpoint while following them: hold
    mocap_timeout_s: PosFloat  # the estimator stale this long: the legs stand, hold


class PrearmConfig(_Strict):
    min_battery_soc: Annotated[float, Field(ge=0.0, le=1.0)]
    max_tilt_deg: PosFloat


class SigningConfig(_Strict):
    # a file with the passphrase (MAVProxy's `signing key PASSPHRASE`: the key is its SHA-256)
    passphrase_file: Path | None = None


class SitlConfig(_Strict):
    personality: Literal["arducopter", "px4"]
    links: LinksConfig
    home: HomeConfig
    guidance: GuidanceConfig
    failsafe: FailsafeConfig
    prearm: PrearmConfig
    signing: SigningConfig
    servo_pwm_range_us: tuple[int, int]  # the legs' servo targets as PWM (SERVO_OUTPUT_RAW)
    servo_range_rad: PosFloat  # the angle at either end of that range


# --- ArduPilot's JSON physics back end (configs/ardupilot.yaml) ---------------------------------


class JsonListenConfig(_Strict):
    host: str  # the interface the physics server binds (SIM_JSON sends to it)
    port: Annotated[int, Field(ge=0, le=65535)]  # 0: any free port (tests)


class ArduPilotMotor(_Strict):
    """One motor of ArduPilot's frame: where AP_MotorsMatrix puts it and which plant rotor it
    drives."""

    motor: Annotated[int, Field(ge=1, le=12)]  # ArduPilot's motor number (Motor1 = 1)
    channel: Annotated[int, Field(ge=1, le=32)]  # SERVOn that outputs it (pwm[n - 1])
    bearing_deg: Annotated[float, Field(ge=-180.0, le=180.0)]  # from the nose, clockwise
    spin: Literal["cw", "ccw"]  # seen from above
    rotor: Annotated[int, Field(ge=0, le=3)]  # the plant's rotor (aero.Quadrotor.set_esc order)


class ArduPilotMotorsConfig(_Strict):
    pwm_min_us: Annotated[int, Field(ge=0, le=3000)]  # MOT_PWM_MIN: duty 0
    pwm_max_us: Annotated[int, Field(ge=0, le=3000)]  # MOT_PWM_MAX: duty 1
    bearing_tolerance_deg: PosFloat  # a plant rotor this close to the motor's bearing is it
    frame: Annotated[list[ArduPilotMotor], Field(min_length=4, max_length=4)]


class ArduPilotRigConfig(_Strict):
    # the ground rig (twin.cosim.scene) holds the airframe until the rotors lift this fraction
    # of the robot's weight, and takes it again when ArduPilot's motors are all at pwm_min and
    # a foot is on the ground
    release_thrust_fraction: Annotated[float, Field(gt=0.0, le=2.0)]


class ArduPilotLegsConfig(_Strict):
    walk_band_m: PosFloat  # the hip this close to the ride height: the feet are down
    walk_speed_mps: PosFloat  # the onboard estimate of the forward speed above this: walk
    walk_max_tilt_deg: Annotated[float, Field(gt=0.0, lt=90.0)]  # tilted more: fallen, stand


class RangefinderConfig(_Strict):
    enabled: bool
    max_m: PosFloat  # out of range (or tilted past the horizon) reads this (RNGFND1_MAX)


class ArduPilotJsonConfig(_Strict):
    listen: JsonListenConfig
    poll_s: PosFloat  # how long one wait for a packet lasts before Ctrl-C is looked at
    motors: ArduPilotMotorsConfig
    rig: ArduPilotRigConfig
    legs: ArduPilotLegsConfig
    rangefinder: RangefinderConfig
    param_file: Path  # the ArduPilot parameters for this frame, relative to this file


# --- `twin bridge` (configs/hardware.yaml): the real robot's links -------------------------------
class MocapLinkConfig(_Strict):
    """Live OptiTrack over NatNet (bridge/natnet.py), and how its frames map to the twin's."""

    rigid_body_id: Annotated[int, Field(ge=0)]  # the robot's rigid body (Motive: Streaming ID)
    up_axis: Literal["y", "z"]  # Motive's up axis (Motive's default: y)
    natnet_version: tuple[int, int]  # the bitstream until the server's info says otherwise
    command_port: Annotated[int, Field(ge=1, le=65535)]
    data_port: Annotated[int, Field(ge=1, le=65535)]
    multicast_group: str  # "" for unicast (Motive: Transmission Type Unicast)
    keepalive_s: PosFloat  # unicast: a NAT_KEEPALIVE this often keeps Motive sending
    timeout_s: PosFloat  # no valid frame of the body this long: mocap lost, the legs stand

    @field_validator("natnet_version")
    @classmethod
    def _supported(cls, v: tuple[int, int]) -> tuple[int, int]:
        return natnet.check_version(v)  # NatNetError is a ValueError: pydantic reports it


class VisionConfig(_Strict):
    """The mocap pose to the autopilot as external vision (VISION_POSITION_ESTIMATE, NED)."""

    rate_hz: Annotated[float, Field(ge=1.0, le=100.0)]


class VehicleLinkConfig(_Strict):
    """The autopilot's MAVLink link (a pymavlink connection string on the command line)."""

    system_id: Annotated[int, Field(ge=1, le=255)]  # the autopilot's
    bridge_system_id: Annotated[int, Field(ge=1, le=255)]  # ours, as a companion computer
    bridge_component_id: Annotated[int, Field(ge=1, le=255)]
    heartbeat_hz: PosFloat
    timeout_s: PosFloat  # nothing from the autopilot this long: link lost, the legs hold
    request_hz: dict[str, PosFloat]  # SET_MESSAGE_INTERVAL asked of the autopilot
    walk_band_m: PosFloat  # the legs walk only this close to the start height (feet down)
    # the measured loop: no ATTITUDE this long, or (IMU-aided) no accelerometer reading: stand
    attitude_timeout_s: PosFloat
    imu_timeout_s: PosFloat


class SupportConfig(_Strict):
    """Weight support from the bridge (``twin.hardware.support``): the walking mode's attitude
    and thrust to a stock autopilot as SET_ATTITUDE_TARGET."""

    rate_hz: Annotated[float, Field(gt=2.0, le=1000.0)]  # PX4 offboard needs more than 2 Hz
    # the autopilot's hover thrust (PX4 MPC_THR_HOVER, ArduCopter MOT_THST_HOVER); None: read
    # from the autopilot's parameter (no setpoints until it answers)
    hover_thrust: Annotated[float, Field(gt=0.0, lt=1.0)] | None = None


class IcsConfig(_Strict):
    ids: tuple[int, int, int, int]  # hip_L knee_L hip_R knee_R on the chain
    echo: bool  # single-wire half-duplex bus: the host reads back what it sends
    range_counts: tuple[int, int]
    centre_counts: int
    travel_deg: PosFloat  # the angle that range_counts spans
    # the stretch (holding gain, 1-127) written to each servo at start, or None to leave the
    # servos' own setting; the twin's servo gains for it are twin.yaml's servo.kp_nm_per_rad
    # and, for the hips where set, servo.hip_kp_nm_per_rad
    stretch: tuple[int, int, int, int] | None = None

    @model_validator(mode="after")
    def _stretch_in_range(self) -> IcsConfig:
        if self.stretch is not None and not all(1 <= v <= 127 for v in self.stretch):
            raise ValueError(f"stretch: each 1-127 (got {list(self.stretch)})")
        return self


class ServoLinkConfig(_Strict):
    rate_hz: PosFloat  # how often the four targets go out
    baud: Annotated[int, Field(gt=0)]
    reply_timeout_s: PosFloat
    signs: tuple[float, float, float, float]  # +1 / -1: servo direction against the joint's
    offsets_rad: tuple[float, float, float, float]  # the joint angle at the servo's centre
    rate_limit_fraction: Annotated[float, Field(gt=0.0, le=1.0)]  # of the datasheet speed
    fault_stand_s: NonNegFloat  # after a bus fault the legs stand at least this long
    ics: IcsConfig


class ChainBarsConfig(_Strict):
    """What the chain without hardware must show (``twin bench bridge``, its test): the steady
    walk's and the stop's figures from the vehicle's truth."""

    both_feet_off_frac: Annotated[float, Field(ge=0.0, le=1.0)]
    stance_foot_speed_median_mps: PosFloat
    stop_both_feet_down_frac: Annotated[float, Field(ge=0.0, le=1.0)]


class HardwareConfig(_Strict):
    mocap: MocapLinkConfig
    vision: VisionConfig
    vehicle: VehicleLinkConfig
    servos: ServoLinkConfig
    support: SupportConfig | None = None  # None: the autopilot carries the robot by itself
    chain_bars: ChainBarsConfig | None = None
