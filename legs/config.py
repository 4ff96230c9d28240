"""Typed, validated configuration of the legs (``configs/legs.yaml``).

The units are in the names; the sources of the figures are in the YAML file next to them.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ModelConfig(_Strict):
    link_length_m: float = Field(gt=0)
    zero_posture_lean_rad: float = Field(gt=0, lt=math.pi / 2)
    joint_range_rad: tuple[float, float]
    foot_radius_m: float = Field(gt=0)
    hip_half_spacing_m: float = Field(gt=0)
    leg_unit_mass_kg: float = Field(gt=0)
    robot_mass_kg: float = Field(gt=0)
    quadrotor_mass_kg: float = Field(gt=0)
    servo_mass_kg: float = Field(gt=0)
    thigh_link_mass_kg: float = Field(gt=0)
    shin_link_mass_kg: float = Field(gt=0)
    link_radius_m: float = Field(gt=0)
    base_slide_armature_kg: float = Field(gt=0)

    @field_validator("joint_range_rad")
    @classmethod
    def _range(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not v[0] < 0 < v[1]:
            raise ValueError("must be [low, high] with low < 0 < high")
        return v

    @field_validator("quadrotor_mass_kg")
    @classmethod
    def _quad(cls, v: float, info: ValidationInfo) -> float:
        legs, total = info.data.get("leg_unit_mass_kg"), info.data.get("robot_mass_kg")
        if legs is not None and total is not None and v + 2 * legs > total:
            raise ValueError(f"with two legs of {legs} kg it exceeds robot_mass_kg {total}")
        return v

    @field_validator("shin_link_mass_kg")
    @classmethod
    def _parts(cls, v: float, info: ValidationInfo) -> float:
        d = info.data
        if all(k in d for k in ("servo_mass_kg", "thigh_link_mass_kg", "leg_unit_mass_kg")):
            parts = 2 * d["servo_mass_kg"] + d["thigh_link_mass_kg"] + v
            if abs(parts - d["leg_unit_mass_kg"]) > 1e-6:
                raise ValueError(
                    f"2 servos + thigh + shin = {parts:.4f} kg must equal leg_unit_mass_kg "
                    f"{d['leg_unit_mass_kg']:.4f} kg"
                )
        return v

    @property
    def connector_mass_kg(self) -> float:
        """What the paper's total leaves for the part that joins legs and quadrotor."""
        return self.robot_mass_kg - self.quadrotor_mass_kg - 2 * self.leg_unit_mass_kg

    @property
    def hip_height_m(self) -> float:
        """Base (hip axis) height at which the feet touch the ground in the zero posture."""
        return 2 * self.link_length_m * math.cos(self.zero_posture_lean_rad) + self.foot_radius_m


class ServoConfig(_Strict):
    stall_torque_nm: float = Field(gt=0)
    no_load_speed_s_per_60deg: float = Field(gt=0)
    kp_nm_per_rad: float = Field(gt=0)
    # the hips' gain where it is not kp_nm_per_rad (the ICS stretch is each servo's own
    # setting); None: every joint on kp_nm_per_rad
    hip_kp_nm_per_rad: float | None = Field(default=None, gt=0)
    response_lag_s: float = Field(ge=0)
    position_noise_rad: float = Field(ge=0)

    def kp_of(self, joint: str) -> float:
        """The position gain of ``joint`` (``hip_L``, ``knee_R``, ...)."""
        if joint.startswith("hip") and self.hip_kp_nm_per_rad is not None:
            return self.hip_kp_nm_per_rad
        return self.kp_nm_per_rad

    @property
    def no_load_speed_rad_s(self) -> float:
        return (math.pi / 3) / self.no_load_speed_s_per_60deg

    @property
    def damping_nms_per_rad(self) -> float:
        """Joint damping that makes the torque-limited servo top out at its no-load speed."""
        return self.stall_torque_nm / self.no_load_speed_rad_s


class ContactConfig(_Strict):
    friction: float = Field(gt=0)
    impratio: float = Field(ge=1)
    solref_timeconst_s: float = Field(gt=0)
    solref_dampratio: float = Field(gt=0)
    touch_site_radius_m: float = Field(gt=0)


class SimConfig(_Strict):
    physics_dt_s: float = Field(gt=0)
    policy_dt_s: float = Field(gt=0)

    @field_validator("policy_dt_s")
    @classmethod
    def _multiple(cls, v: float, info: ValidationInfo) -> float:
        dt = info.data.get("physics_dt_s")
        if dt is not None:
            ratio = v / dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ValueError(f"must be an integer multiple of physics_dt_s {dt} (got {v})")
        return v

    @property
    def frame_skip(self) -> int:
        return round(self.policy_dt_s / self.physics_dt_s)


class RewardConfig(_Strict):
    alpha: float = Field(gt=0)
    beta: float = Field(gt=0)
    epsilon: float = Field(gt=0)


class PaperMotionConfig(_Strict):
    source: Literal["paper"] = "paper"
    a: float
    b: float
    v_max_mps: float = Field(gt=0)
    c: float = Field(ge=0)
    mu: float
    sigma2: float = Field(ge=0)
    k: int = Field(ge=1)
    # the episode's first speed drawn uniformly in [0, this] before the first step's jump (a
    # choice beyond the paper, whose episodes start at rest: 0).  Algorithm 2's random walk
    # from rest reaches the upper speeds seldom in an episode; a walker trained for them can
    # start there
    start_max_mps: float = Field(default=0.0, ge=0)

    @field_validator("b")
    @classmethod
    def _b(cls, v: float, info: ValidationInfo) -> float:
        a = info.data.get("a")
        if a is not None and not a < v:
            raise ValueError(f"must be greater than a = {a} (X ~ U(a, b))")
        return v

    @field_validator("start_max_mps")
    @classmethod
    def _start(cls, v: float, info: ValidationInfo) -> float:
        top = info.data.get("v_max_mps")
        if top is not None and v > top:
            raise ValueError(f"must be at most v_max_mps = {top}")
        return v


def check_knots(speeds_mps: list[float], values: list[float], name: str) -> None:
    """A speed schedule's knots (``ValueError``): one of ``name`` for each speed, the speeds
    increasing strictly."""
    if len(values) != len(speeds_mps):
        raise ValueError(f"{name}: {len(values)} for {len(speeds_mps)} speeds_mps")
    if any(b <= a for a, b in zip(speeds_mps, speeds_mps[1:], strict=False)):
        raise ValueError(f"speeds_mps must increase strictly, got {speeds_mps}")


def value_at(
    speed_mps: float, speeds_mps: list[float], values: list[float], at_rest: float
) -> float:
    """A speed schedule's value: linear through (0, ``at_rest``) and the knots, the last
    beyond them."""
    v0, s0 = 0.0, at_rest
    for v1, s1 in zip(speeds_mps, values, strict=True):
        if speed_mps < v1:
            return s0 + (s1 - s0) * (speed_mps - v0) / (v1 - v0)
        v0, s0 = v1, s1
    return s0


class DutyBySpeed(_Strict):
    """A gait clock's duty at rising walking speeds (m/s)."""

    speeds_mps: list[Annotated[float, Field(ge=0)]] = Field(min_length=2)
    duties: list[Annotated[float, Field(gt=0, lt=1)]] = Field(min_length=2)

    @model_validator(mode="after")
    def _knots(self) -> DutyBySpeed:
        check_knots(self.speeds_mps, self.duties, "duties")
        return self


class StrideShareBySpeed(_Strict):
    """A similarity clock's stride share at rising walking speeds (m/s)."""

    speeds_mps: list[Annotated[float, Field(ge=0)]] = Field(min_length=2)
    shares: list[Annotated[float, Field(gt=0, le=1)]] = Field(min_length=2)

    @model_validator(mode="after")
    def _knots(self) -> StrideShareBySpeed:
        check_knots(self.speeds_mps, self.shares, "shares")
        return self


class GaitClockConfig(_Strict):
    """The gait clock a ``+clock`` policy observes (``legs.env.Observation``): a phase from the
    policy's first step, the left foot's stance the first ``duty`` of each cycle and the right
    foot's the same half a cycle later (the coupled env's ``clock`` term asks for that
    pattern).  ``cadence``: ``fixed``, a cycle at ``frequency_hz``; ``similarity``, the cycle
    of dynamic similarity at the body's forward speed the policy observes (the speed over the
    stride of ``legs.metrics.similarity_stride_m`` with the model's hip height: a clock that
    stops when the body stands and quickens with its speed, as animals' walks do);
    ``stride_share``: a similarity clock's stride as a share of that stride (its cadence the
    inverse share quicker: 0.5 asks for half the stride at twice the cadence).
    ``stride_share_by_speed``: that share scheduled on the speed the clock runs at, linear
    through (0, ``stride_share``) and its knots, the last beyond them (a longer stride at
    speed is a slower cadence and a longer swing: the swing's time, not its height, is what
    the servos' bandwidth bounds).
    ``duty_by_speed``: the duty scheduled on the walking command, linear through (0,
    ``duty``) and its knots, the last beyond them, as the walking share's ``by_speed`` (a
    walk's duty falls as it quickens: the swing foot's mean speed about the hip is v d / (1 -
    d), and the servos' top speed bounds it).  ``stand_below_mps``: below this walking command
    the pattern is a stand, both feet down (a duty of 1: no swing asked), as Algorithm 1 asks
    of a body at rest, and the clock the policy observes reads (0, 0) (legged_gym-style gait
    policies zero their clock inputs at a standing command); Algorithm 2's clip at 0 stops the
    paper's body for single steps and short runs of them while it crawls, and a walk caught
    mid-swing there pays alpha + beta for each.  ``at_rest``: what a similarity clock does
    while its speed is 0 (it stands still): ``hold`` its phase, or move it on to the middle of
    its next double support (``double_support``: both feet in stance, which needs a duty above
    0.5), so that the clock a policy observes at rest reads the stance of both feet Algorithm
    1 asks for there, and the walk resumes from it."""

    cadence: Literal["fixed", "similarity"] = "fixed"
    frequency_hz: float | None = Field(default=None, gt=0)
    duty: float = Field(gt=0, lt=1)
    stride_share: float = Field(default=1.0, gt=0, le=1)
    stride_share_by_speed: StrideShareBySpeed | None = None
    duty_by_speed: DutyBySpeed | None = None
    stand_below_mps: float = Field(default=0.0, ge=0)
    at_rest: Literal["hold", "double_support"] = "hold"

    def duty_at(self, speed_mps: float) -> float:
        """The duty at a walking command of ``speed_mps`` (1 below ``stand_below_mps``)."""
        if speed_mps < self.stand_below_mps:
            return 1.0
        s = self.duty_by_speed
        if s is None:
            return self.duty
        return value_at(speed_mps, s.speeds_mps, s.duties, self.duty)

    def rest_phase(self, phase: float) -> float:
        """Where the clock at ``phase`` (cycles) stands at rest (``at_rest``): the phase held,
        or the middle of the next double support (the left foot down the first duty of each
        cycle, the right half a cycle later: both down from 0 and from 0.5 for duty - 0.5)."""
        if self.at_rest == "hold":
            return phase
        half = 0.5 * (self.duty_at(0.0) - 0.5)
        for mid in (half, 0.5 + half):
            if phase <= mid:
                return mid
        return half

    def stride_share_at(self, speed_mps: float) -> float:
        """A similarity clock's stride share at a speed of ``speed_mps``."""
        s = self.stride_share_by_speed
        if s is None:
            return self.stride_share
        return value_at(speed_mps, s.speeds_mps, s.shares, self.stride_share)

    @model_validator(mode="after")
    def _frequency(self) -> GaitClockConfig:
        if self.cadence == "fixed" and self.frequency_hz is None:
            raise ValueError("frequency_hz: a fixed cadence needs it")
        if self.cadence == "similarity" and self.frequency_hz is not None:
            raise ValueError("frequency_hz: the similarity cadence takes none (the speed sets it)")
        if self.cadence == "fixed" and self.stride_share != 1.0:
            raise ValueError("stride_share: only a similarity cadence takes it")
        if self.cadence == "fixed" and self.stride_share_by_speed is not None:
            raise ValueError("stride_share_by_speed: only a similarity cadence takes it")
        if self.at_rest == "double_support":
            if self.cadence == "fixed":
                raise ValueError("at_rest: only a similarity cadence stands still at rest")
            if self.duty_at(0.0) <= 0.5:
                raise ValueError(
                    f"at_rest: double_support needs a duty above 0.5 at rest, got "
                    f"{self.duty_at(0.0)}"
                )
        return self

    def meta(self) -> dict:
        """What a policy's export records of its clock (``stride_share`` where it is not 1,
        the stride share's and the duty's schedules and the stand's speed where set, so that
        an export from before they were settings reads the same)."""
        d = self.model_dump()
        if d["stride_share"] == 1.0:
            del d["stride_share"]
        if d["stride_share_by_speed"] is None:
            del d["stride_share_by_speed"]
        if d["duty_by_speed"] is None:
            del d["duty_by_speed"]
        if d["stand_below_mps"] == 0.0:
            del d["stand_below_mps"]
        if d["at_rest"] == "hold":
            del d["at_rest"]
        return d


class EnvConfig(_Strict):
    episode_steps: int = Field(ge=1)
    observation: Literal["paper", "extended"]
    reward_sampling: Literal["instant", "interval"]
    reward: RewardConfig
    body_motion: PaperMotionConfig
    reset_noise_rad: float = Field(ge=0)
    gait_clock: GaitClockConfig | None = None  # needed by a +clock observation only


class TrainConfig(_Strict):
    """PPO settings; the paper's Table I where it gives them."""

    total_timesteps: int = Field(ge=1)
    n_envs: int = Field(ge=1)
    # batched: the task's batched vector env, where it has one (the coupled env's robots in one
    # batch, twin.envs.batched)
    vec_env: Literal["dummy", "subproc", "batched"]
    torch_threads: int = Field(ge=1)
    learning_rate: float = Field(gt=0)
    n_epochs: int = Field(ge=1)
    batch_size: int = Field(ge=1)
    gamma: float = Field(gt=0, le=1)
    clip_range: float = Field(gt=0)
    net_arch: list[int] = Field(min_length=1)
    activation: Literal["tanh", "relu"]
    n_steps: int = Field(ge=1)
    gae_lambda: float = Field(gt=0, le=1)
    ent_coef: float = Field(ge=0)
    log_std_init: float
    # a fine-tune's action noise: None keeps the saved model's; a log std sets every joint's
    # (to explore again: a converged policy's noise can be 1 % of the range)
    fine_tune_log_std: float | None = None
    symmetric: bool  # the left-right symmetric policy (legs.symmetric_policy)
    # the untrained policy's mean action: the middle of each joint's range (SB3's zero output
    # bias) or the legs' zero posture (legged_gym's default joint positions)
    start_posture: Literal["range_mid", "zero_pose"]
    checkpoint_every: int = Field(ge=1)
    observation: Literal["paper", "extended"]
    reward_sampling: Literal["instant", "interval"]


class BarsConfig(_Strict):
    """What a shipped policy must reach (issue: beat the paper's ~70 %)."""

    return_pct_min: float
    stance_foot_speed_median_max_mps: float = Field(gt=0)
    midstance_foot_speed_mean_max_mps: float = Field(gt=0)


class EvalConfig(_Strict):
    bars: BarsConfig
    speeds_mps: list[float] = Field(min_length=1)
    window_m: tuple[float, float]
    ramp_accel_mps2: float = Field(gt=0)
    episodes: int = Field(ge=1)
    midstance_trim_s: float = Field(ge=0)

    @field_validator("window_m")
    @classmethod
    def _window(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not 0 <= v[0] < v[1]:
            raise ValueError("must be [start, end] with 0 <= start < end")
        return v

    @field_validator("speeds_mps")
    @classmethod
    def _speeds(cls, v: list[float]) -> list[float]:
        if any(not x > 0 for x in v):
            raise ValueError("must all be > 0")
        return v


class LegsConfig(_Strict):
    """The whole of ``configs/legs.yaml``."""

    model: ModelConfig
    servo: ServoConfig
    contact: ContactConfig
    sim: SimConfig
    env: EnvConfig
    train: TrainConfig
    eval: EvalConfig
