"""The typed configuration of the quadrotor (``configs/aero.yaml``), owned by ``aero``.

Ranges are checked here, so that a bad value fails at load time with the key that is wrong.
Physical figures of the airframe itself (motors, propellers, battery cells, inertia) live in the
JSBSim model under ``aero/models/``; this file holds what a user varies between runs.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

Vec3 = tuple[float, float, float]
_Pos = Annotated[float, Field(gt=0.0)]
_NonNeg = Annotated[float, Field(ge=0.0)]
PosVec3 = tuple[_Pos, _Pos, _Pos]
NonNegVec3 = tuple[_NonNeg, _NonNeg, _NonNeg]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PayloadConfig(_Strict):
    """The legs and their connector as one point mass, and where their loads act.

    ``point_mass`` true carries ``mass_kg`` in JSBSim's mass model (the airframe flies with
    the legs' weight and inertia); false leaves it out, for the coupled twin that brings the
    legs' weight back as a force through the external load at ``attachment_frd_m``.
    """

    mass_kg: Annotated[float, Field(ge=0.0, le=2.0)]
    point_mass: bool
    # body FRD, metres from the airframe CG
    position_frd_m: Vec3
    attachment_frd_m: Vec3


class BatteryConfig(_Strict):
    initial_soc: Annotated[float, Field(ge=0.05, le=1.0)]


class TurbulenceConfig(_Strict):
    """JSBSim's MIL-F-8785C (Dryden, ``milspec``) or Tustin turbulence, or none."""

    kind: Literal["none", "milspec", "tustin"]
    wind_at_6m_mps: Annotated[float, Field(ge=0.0, le=30.0)]
    severity: Annotated[int, Field(ge=0, le=7)]


class WindConfig(_Strict):
    steady_ned_mps: Vec3
    turbulence: TurbulenceConfig


class StartConfig(_Strict):
    latitude_deg: Annotated[float, Field(ge=-85.0, le=85.0)]
    longitude_deg: Annotated[float, Field(ge=-180.0, le=180.0)]
    ground_elevation_m: Annotated[float, Field(ge=-400.0, le=5000.0)]
    height_m: Annotated[float, Field(ge=0.0, le=500.0)]
    yaw_deg: Annotated[float, Field(ge=-180.0, le=180.0)]
    roll_deg: Annotated[float, Field(ge=-60.0, le=60.0)]
    pitch_deg: Annotated[float, Field(ge=-60.0, le=60.0)]
    spin_up_s: Annotated[float, Field(ge=0.0, le=5.0)]


class RateGains(_Strict):
    """Body-rate PID (roll, pitch, yaw) as angular-acceleration gains: torque = J times this."""

    p: PosVec3
    i: NonNegVec3
    d: NonNegVec3
    i_limit_radps2: NonNegVec3
    max_rate_dps: PosVec3
    d_lpf_hz: Annotated[float, Field(gt=0.0)]


class AttitudeGains(_Strict):
    p: PosVec3
    yaw_weight: Annotated[float, Field(ge=0.0, le=1.0)]


class VelocityGains(_Strict):
    p_xy: Annotated[float, Field(gt=0.0)]
    i_xy: Annotated[float, Field(ge=0.0)]
    d_xy: Annotated[float, Field(ge=0.0)]
    p_z: Annotated[float, Field(gt=0.0)]
    i_z: Annotated[float, Field(ge=0.0)]
    d_z: Annotated[float, Field(ge=0.0)]
    i_limit_mps2: Annotated[float, Field(gt=0.0)]
    d_lpf_hz: Annotated[float, Field(gt=0.0)]


class PositionGains(_Strict):
    p_xy: Annotated[float, Field(gt=0.0)]
    p_z: Annotated[float, Field(gt=0.0)]


class LimitsConfig(_Strict):
    max_tilt_deg: Annotated[float, Field(gt=0.0, le=80.0)]
    max_speed_xy_mps: Annotated[float, Field(gt=0.0, le=30.0)]
    max_climb_mps: Annotated[float, Field(gt=0.0, le=10.0)]
    max_descent_mps: Annotated[float, Field(gt=0.0, le=10.0)]
    max_accel_xy_mps2: Annotated[float, Field(gt=0.0, le=30.0)]
    min_rotor_thrust_frac: Annotated[float, Field(ge=0.0, le=0.5)]


class ControllerConfig(_Strict):
    rate: RateGains
    attitude: AttitudeGains
    velocity: VelocityGains
    position: PositionGains
    limits: LimitsConfig


class AeroConfig(_Strict):
    """Everything ``aero`` needs for one run: rate, payload, battery, wind, start, controller."""

    physics_rate_hz: Annotated[int, Field(ge=100, le=10000)]
    log_rate_hz: Annotated[int, Field(gt=0)]
    # JSBSim's simulation/randomseed is a C int: a larger seed wraps silently
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)]
    payload: PayloadConfig
    battery: BatteryConfig
    wind: WindConfig
    start: StartConfig
    controller: ControllerConfig

    @field_validator("physics_rate_hz")
    @classmethod
    def _whole_microseconds(cls, v: int) -> int:
        # DESIGN.md, Time: one master clock in integer microseconds of simulated time
        if 1_000_000 % v:
            raise ValueError(
                f"the step 1/{v} s is not a whole number of microseconds (the master clock's"
                " unit); use a rate that divides 1000000"
            )
        return v

    @field_validator("log_rate_hz")
    @classmethod
    def _log_divides_physics(cls, v: int, info: ValidationInfo) -> int:
        rate = info.data.get("physics_rate_hz")
        if rate is not None and rate % v:
            raise ValueError(f"must divide physics_rate_hz ({rate}): the log takes every n-th step")
        return v

    @property
    def dt_us(self) -> int:
        """The physics step in integer microseconds."""
        return 1_000_000 // self.physics_rate_hz

    @property
    def log_every(self) -> int:
        """Physics steps per log row."""
        return self.physics_rate_hz // self.log_rate_hz


class PublishedConfig(_Strict):
    """The vehicle's published figures that ``twin aero check`` sets the model against, each
    with its source in ``configs/aero.yaml`` (issue 12)."""

    mass_kg: Annotated[float, Field(gt=0.0, le=10.0)]
    top_speed_mps: Annotated[float, Field(gt=0.0, le=40.0)]
    tilt_at_top_speed_deg: Annotated[float, Field(gt=0.0, le=80.0)]
    climb_mps: Annotated[float, Field(gt=0.0, le=10.0)]
    descent_mps: Annotated[float, Field(gt=0.0, le=10.0)]
    hover_time_min: Annotated[float, Field(gt=0.0, le=120.0)]
    max_thrust_per_rotor_kg: Annotated[float, Field(gt=0.0, le=5.0)]
    motor_time_constant_s: Annotated[float, Field(gt=0.0, le=1.0)]


class CheckConfig(_Strict):
    """The manoeuvres of ``twin aero check`` (issue 3 sets the sizes, issue 12 the published
    figures)."""

    attitude_step_deg: Annotated[float, Field(gt=0.0, le=45.0)]
    velocity_step_mps: Annotated[float, Field(gt=0.0, le=10.0)]
    load_step_n: Annotated[float, Field(gt=0.0, le=20.0)]
    forward_speeds_mps: Annotated[
        list[Annotated[float, Field(gt=0.0, le=10.0)]], Field(min_length=1)
    ]
    gust_speed_mps: Annotated[float, Field(gt=0.0, le=15.0)]
    gust_rise_s: Annotated[float, Field(gt=0.0, le=5.0)]
    gust_hold_s: Annotated[float, Field(ge=0.0, le=10.0)]
    recovery_band_m: Annotated[float, Field(gt=0.0, le=1.0)]
    published: PublishedConfig


class AeroFile(_Strict):
    """The whole of ``configs/aero.yaml``: the vehicle and the checks run on it."""

    vehicle: AeroConfig
    check: CheckConfig
