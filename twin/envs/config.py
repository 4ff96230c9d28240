"""The typed configuration of the coupled training env (``configs/train_coupled.yaml``).

The task's own settings (how Algorithm 2 drives the autopilot, what the policy observes), the
domain randomisation and the optional reward terms; the robot itself is the twin's
(``configs/twin.yaml`` and the files it names), PPO's settings the legs' ``train`` section with
the overrides given here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from twin.config import default_config, load
from twin.errors import InputError

_NonNeg = Annotated[float, Field(ge=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Range(_Strict):
    """A uniform range ``[low, high]`` for one randomised figure; ``enabled`` false keeps it at
    its nominal value (the scale 1, or the offset 0)."""

    enabled: bool = True
    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if not self.low <= self.high:
            raise ValueError(f"need low <= high (got {self.low}, {self.high})")
        return self


class RandomisationConfig(_Strict):
    """Domain randomisation, drawn at every reset of a training env (legged_gym's shape: one
    section of named ranges, each on or off).  Scales multiply the nominal figure; the mocap's
    are absolute values.  ``enabled`` false (the default, and always in evaluation) turns the
    whole section off."""

    enabled: bool = False
    servo_kp_scale: Range
    servo_stall_torque_scale: Range
    servo_lag_scale: Range
    leg_mass_scale: Range
    airframe_mass_scale: Range
    friction_scale: Range
    mocap_latency_s: Range
    mocap_noise_std_m: Range
    # wind: a steady wind from a random horizontal direction (m/s) and MIL-F-8785C turbulence
    # (JSBSim's milspec, its intensity set by the wind speed at 6 m, m/s; 0 turns it off)
    wind_speed_mps: Range
    turbulence_wind_at_6m_mps: Range


class RewardTermsConfig(_Strict):
    """Optional training terms, each a weight that multiplies a penalty (0 turns it off, the
    default); every term is in ``info`` whatever its weight.  The score reported is always
    Algorithm 1's."""

    hip_torque: _NonNeg = 0.0  # per (mean |hip torque| / stall torque)^2 over the step
    ground_force: _NonNeg = 0.0  # per (ground force beyond the legs' share of the weight / weight)
    action_rate: _NonNeg = 0.0  # per squared norm of the change of the normalised action
    pitch_rate: _NonNeg = 0.0  # per (airframe pitch rate, rad/s)^2
    pitch: _NonNeg = 0.0  # per (airframe pitch, rad)^2
    # per (heading off the one the vehicle is asked to hold, rad)^2: a fall's third cause
    # (env.fall_heading_deg), the legs' yaw moment beyond the rotors' authority
    heading: _NonNeg = 0.0
    flight: _NonNeg = 0.0  # per fraction of the step with neither foot on the ground
    feet_off: _NonNeg = 0.0  # per share of the feet off the ground, mean over the step
    # per share of the step and the feet off the gait clock's pattern (the legs' env.gait_clock)
    clock: _NonNeg = 0.0
    # per shortfall of the swing feet below the clock's swing of env.swing_height_m (its
    # share of that height, the mean over the swings' rows), while the body moves
    swing_height: _NonNeg = 0.0
    # per the gait clock's phases scored smoothly while the body moves (Siekmann et al. 2021):
    # a swing foot's ground force over the legs' share of the weight, a stance foot's speed
    # over the command's, each at most 1, the mean over the rows and feet
    periodic: _NonNeg = 0.0


class TurnsConfig(_Strict):
    """Turns in the coupled env's commands: at each of Algorithm 2's jumps that does not
    start a standing phase, with ``prob`` a yaw rate drawn uniformly within
    ``max_yaw_rate_dps`` either way (else straight on), held while the speed command is at
    most ``max_speed_mps`` (above it, straight on), the setpoint's yaw rate moving toward it
    at ``yaw_accel_dps2``."""

    prob: Annotated[float, Field(ge=0.0, le=1.0)]
    max_yaw_rate_dps: Annotated[float, Field(gt=0.0)]
    max_speed_mps: Annotated[float, Field(gt=0.0)]
    yaw_accel_dps2: Annotated[float, Field(gt=0.0)]


class CoupledTaskConfig(_Strict):
    """How the task drives the coupled plant (twin/envs/coupled.py)."""

    velocity_source: Literal["estimator", "truth"]
    body_state: bool  # add hip height error, vertical speed, pitch and pitch rate to the obs
    clock: bool = False  # add the gait clock (the legs' env.gait_clock) to the obs
    setpoint_accel_mps2: Annotated[float, Field(gt=0.0)]
    stand_prob: Annotated[float, Field(ge=0.0, le=1.0)]
    settle_s: _NonNeg
    # the episode ends early if the robot falls: pitch or roll beyond this, or the hip beyond
    # this distance from the ride height
    fall_tilt_deg: Annotated[float, Field(gt=0.0, le=90.0)]
    fall_height_error_m: Annotated[float, Field(gt=0.0)]
    # or the heading this far from the one the vehicle is asked to hold
    fall_heading_deg: Annotated[float, Field(gt=0.0, le=180.0)] = 180.0
    # the swing foot's height at mid-swing that reward_terms.swing_height asks for
    swing_height_m: Annotated[float, Field(gt=0.0)] | None = None
    # turns in the commands (none: Algorithm 2 walks straight on along x)
    turns: TurnsConfig | None = None


class ReferenceGaitConfig(_Strict):
    """The scripted reference gait (twin/envs/reference.py): what a gait at the policy's rate
    that knows the plant's state can do on the coupled body."""

    # one stride of each leg; none: the env's gait clock's (the legs' env.gait_clock, fixed or
    # at the cadence of dynamic similarity), in its phase, the policy's clock observation
    period_s: Annotated[float, Field(gt=0.0)] | None
    duty: Annotated[float, Field(gt=0.0, lt=1.0)]  # the share of it a foot is on the ground
    lift_m: _NonNeg  # the swing foot's clearance at mid-swing
    press_m: _NonNeg  # the stance foot's target below the ground, from the measured hip


class BatchConfig(_Strict):
    """The batched vector env (``train.vec_env: batched``, twin/envs/batched.py): the envs'
    robots in ``workers`` processes, each one ``mujoco.batch.Batch`` of ``threads`` threads."""

    workers: Annotated[int, Field(ge=1)] = 1
    threads: Annotated[int, Field(ge=1)] = 1


class CoupledFile(_Strict):
    """The whole of ``configs/train_coupled.yaml``."""

    twin: str  # the twin's config, relative to this file
    env: CoupledTaskConfig
    randomisation: RandomisationConfig
    reward_terms: RewardTermsConfig = RewardTermsConfig()
    reference_gait: ReferenceGaitConfig | None = None
    # of train.n_envs, how many are the paper's own env (PseudoLocomotion-v0 on the legs file as
    # written, the body state 0), trained beside the coupled ones (twin/envs/training.py)
    paper_envs: Annotated[int, Field(ge=0)] = 0
    # the paper envs' episodes start at a speed drawn up to this (the legs file's
    # env.body_motion.start_max_mps; none: the legs file's own): 0 trains them on the paper's
    # episodes from rest, Algorithm 2 crawling and stopping as the paper's evaluation scores it
    paper_start_max_mps: Annotated[float, Field(ge=0)] | None = None
    batch: BatchConfig = BatchConfig()
    train: dict[str, Any] = {}  # overrides of the legs' train section (legs/config.py)


def load_coupled(path: Path | None = None) -> tuple[CoupledFile, Path]:
    """``configs/train_coupled.yaml`` (or ``path``) and the twin config path it names."""
    path = Path(path) if path is not None else default_config("train_coupled.yaml")
    cfg = load(path, CoupledFile)
    twin_path = (path.parent / cfg.twin).resolve()
    if not twin_path.is_file():
        raise InputError(f"{path}: twin: {twin_path} not found")
    return cfg, twin_path
