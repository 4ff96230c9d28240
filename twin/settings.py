"""The typed configuration of the twin itself (``configs/twin.yaml``), owned by ``twin``.

It names the files that configure the parts (quadrotor, legs, estimation, scenario), says how the
legs hang from the quadrotor and at which rates the slow loops run.  ``load_setup`` reads all of
them through the one loader and checks that they agree (one physics step for both engines).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from aero.config import AeroConfig, AeroFile
from legs.config import LegsConfig, check_knots, value_at
from twin.clock import divider
from twin.config import REPO_ROOT, default_config, load, validate
from twin.cosim.scene import CouplingConfig
from twin.errors import InputError
from twin.onboard.estimator import EstimationFile, load_estimation
from twin.scenario import Reference, Scenario, reference

_Pos = Annotated[float, Field(gt=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class FilesConfig(_Strict):
    """Config files of the parts, relative to the twin's file; the policy relative to the
    repository root (where the shipped one lives) unless absolute."""

    aero: str
    legs: str
    estimation: str
    scenario: str
    policy: str


class RatesConfig(_Strict):
    policy_hz: _Pos
    log_hz: _Pos
    # the autopilot's loop, the quadrotor's force model (JSBSim) and the IMU's sampling: every
    # k-th MuJoCo step, their outputs held between (PX4's SITL steps its physics lockstep at
    # 250 Hz, ArduCopter's main loop runs at 400 Hz); the policy's and the mocap's periods are
    # whole numbers of it.  None: at the physics rate, in lockstep (1 kHz)
    autopilot_hz: _Pos | None = None


class PolicyLoopConfig(_Strict):
    """How the policy is closed around the legs (twin/onboard/loop.py, ``Onboard``).

    ``measured``: the policy reads the twin's joint sensors and its targets drive the twin's
    servos.  ``shadow``: the paper's loop on hardware (III.B): the policy drives a copy of its
    training model, whose body moves at the estimated velocity, and the twin's servos follow
    that copy's joint angles, streamed every physics step.
    """

    joint_angles: Literal["measured", "shadow"]
    # standing, the legs hold the zero posture (zero_pose) or the policy stands them itself, as
    # in the coupled env's standing phases (policy; the measured loop only)
    stand: Literal["zero_pose", "policy"]
    # between policy steps the servo targets are held (hold) or ramped linearly from the last
    # step's to the new over the policy period (ramp; the measured loop only)
    targets: Literal["hold", "ramp"]


class ShareSchedule(_Strict):
    """The walking mode's share at given speed setpoints (WeightSupportConfig.by_speed)."""

    speeds_mps: Annotated[list[_Pos], Field(min_length=1)]  # strictly increasing
    shares: list[Annotated[float, Field(ge=0.0, le=1.0)]]  # the vehicle's, one per speed

    @model_validator(mode="after")
    def _knots(self) -> ShareSchedule:
        check_knots(self.speeds_mps, self.shares, "shares")
        return self

    def share_at(self, speed_mps: float, at_rest: float) -> float:
        """Linear through (0, ``at_rest``) and the knots, the last share beyond them."""
        return value_at(speed_mps, self.speeds_mps, self.shares, at_rest)


class WeightSupportConfig(_Strict):
    """The autopilot's walking mode (``aero.controller.Setpoint.weight_support``): the vehicle
    carries ``vehicle_share`` of the robot's weight, the legs the rest, with a height loop of
    its own gains and no integrator (a body-weight-support rig, not a stiff height hold).
    In the twin's flights, while the legs stand in their zero posture, the vehicle carries
    ``stand_share`` instead (the rig lets a standing robot bear more of its weight), the share
    moving between the two at ``share_rate_per_s``; a policy that stands the legs
    (``policy.stand: policy``) stands on ``vehicle_share``, as the coupled env trained it.
    With ``by_speed`` the walking share follows the speed setpoint (:meth:`share_at`), in the
    coupled env and in the twin's flights alike."""

    vehicle_share: Annotated[float, Field(ge=0.0, le=1.0)]
    stand_share: Annotated[float, Field(ge=0.0, le=1.0)]
    share_rate_per_s: Annotated[float, Field(gt=0.0)]  # share per second
    pos_p_z: Annotated[float, Field(ge=0.0)]  # 1/s, height error to vertical speed
    vel_p_z: Annotated[float, Field(ge=0.0)]  # 1/s, vertical speed error to acceleration
    # the walking share scheduled on the speed setpoint, as a treadmill rig's unloading is set
    # per speed: the vehicle carries vehicle_share at rest and shares[i] at speeds_mps[i],
    # linear between, the last beyond (:meth:`share_at`); none: vehicle_share at every speed
    by_speed: ShareSchedule | None = None
    # the rig's height while the legs walk, from the ride height (m; negative: lower, the legs
    # bearing on the floor): the walking segments' reference and the height the policy's body
    # state is measured from, in the coupled env and the twin's flights (walk_mode
    # weight_support; the stands keep the ride height)
    height_offset_m: Annotated[float, Field(ge=-0.05, le=0.05)] = 0.0

    def share_at(self, speed_mps: float) -> float:
        """The walking share at this speed setpoint (m/s, its magnitude)."""
        if self.by_speed is None:
            return self.vehicle_share
        return self.by_speed.share_at(abs(speed_mps), self.vehicle_share)


class AutopilotConfig(_Strict):
    """How the twin flies the built-in autopilot (twin/autopilot.py).

    ``inertia``: what the rate loop's torques assume (its gains are angular accelerations),
    ``bolted`` (airframe, connector, hip servos) or ``composite`` (the whole robot, legs in
    their pose), walking and standing.  ``stand_ground_contact``: while the legs stand, the
    autopilot knows the feet are on the ground (``aero.controller.Setpoint.ground_contact``).
    """

    walk_inertia: Literal["bolted", "composite"]
    stand_inertia: Literal["bolted", "composite"]
    stand_ground_contact: bool
    # the walking mode's share and gains; the coupled training env (twin/envs/) flies with it
    weight_support: WeightSupportConfig | None = None
    # how the twin's own flights (twin fly, twin sitl) carry the robot while the legs walk:
    # ``hold``, the autopilot's position hold (the body the shipped, paper-trained policy
    # expects: one the vehicle holds), or ``weight_support``, the walking mode above (the body a
    # policy trained on the coupled env expects)
    walk_mode: Literal["hold", "weight_support"] = "hold"

    def walk_height_offset_m(self) -> float:
        """Where the twin's flights hold the hip while the legs walk, from the ride height:
        the walking mode's ``height_offset_m``, 0 in the position hold."""
        if self.walk_mode != "weight_support" or self.weight_support is None:
            return 0.0
        return self.weight_support.height_offset_m

    @model_validator(mode="after")
    def _walk_mode_needs_its_section(self) -> AutopilotConfig:
        if self.walk_mode == "weight_support" and self.weight_support is None:
            raise ValueError("walk_mode weight_support needs the weight_support section")
        return self


class WalkingBarsConfig(_Strict):
    """What ``twin legs check`` holds a walking policy to in the twin's own flight (issue 9's
    acceptance): each seed's flight of the scenario, in the ``measured`` loop."""

    seeds: list[int] = Field(min_length=1)
    # seeds no training or tuning looked at (`twin legs check --held-out` flies them instead)
    held_out_seeds: list[int] = Field(min_length=1)
    segments: list[str] = Field(min_length=1)  # the walking segments, in rising speed
    stance_foot_speed_median_mps: _Pos
    midstance_foot_speed_mean_mps: _Pos
    stance_foot_speed_mean_mps: _Pos
    both_feet_off_frac: Annotated[float, Field(ge=0.0, le=1.0)]
    airframe_pitch_deg: _Pos  # |pitch| at most, in each walking segment
    hip_height_error_p95_m: _Pos
    peak_tether_load_weights: _Pos  # the flight's peak tether load, in robot weights
    stop_both_feet_down_frac: Annotated[float, Field(ge=0.0, le=1.0)]  # of the end window
    segment_velocity_rmse_mps: _Pos  # the estimator's, in every segment
    paper_return_pct: Annotated[float, Field(ge=0.0, le=100.0)]  # `twin legs eval`, paper env


class SwingHeightBar(_Strict):
    """The least median swing height by speed: ``at_least_m[i]`` from ``from_speeds_mps[i]``
    on, up to the next (a step schedule from rest)."""

    from_speeds_mps: Annotated[list[Annotated[float, Field(ge=0.0)]], Field(min_length=1)]
    at_least_m: list[_Pos]

    @model_validator(mode="after")
    def _steps(self) -> SwingHeightBar:
        v = self.from_speeds_mps
        if len(self.at_least_m) != len(v):
            raise ValueError(f"at_least_m: {len(self.at_least_m)} for {len(v)} from_speeds_mps")
        if v[0] != 0.0 or any(b <= a for a, b in zip(v, v[1:], strict=False)):
            raise ValueError(f"from_speeds_mps must start at 0 and increase strictly, got {v}")
        return self

    def at(self, speed_mps: float) -> float:
        """The bar at this speed."""
        bar = self.at_least_m[0]
        for v, h in zip(self.from_speeds_mps, self.at_least_m, strict=True):
            if speed_mps >= v:
                bar = h
        return bar


class CadenceRatioBar(_Strict):
    """The cadence at ``speeds_mps[1]`` at least ``at_least`` times that at ``speeds_mps[0]``
    (the straight walking segments at those speeds, where a scenario has both)."""

    speeds_mps: tuple[_Pos, _Pos]
    at_least: _Pos

    @model_validator(mode="after")
    def _order(self) -> CadenceRatioBar:
        if self.speeds_mps[1] <= self.speeds_mps[0]:
            raise ValueError(f"speeds_mps must be [slow, fast], got {list(self.speeds_mps)}")
        return self


class GaitBarsConfig(_Strict):
    """What ``twin legs check`` holds a natural gait to (issue 29), in each barred segment of
    both scenarios (``walking.segments`` of the default, ``range.segments`` of the range): the
    swing foot's median peak height and the stride against dynamic similarity
    (``legs.metrics``); over each flight's straight segments the cadence rising with speed and
    its ratio between two speeds."""

    swing_height_median_m: SwingHeightBar
    stride_vs_similarity: _Pos  # the stride at least this fraction of dynamic similarity's
    cadence_ratio: CadenceRatioBar


class RangeBarsConfig(_Strict):
    """The range scenario ``twin legs check`` flies beside the default one (issue 29), on the
    same seeds, its ``segments`` (walking and turning) held to ``walking``'s figures."""

    scenario: str  # relative to the twin's file
    segments: list[str] = Field(min_length=1)


class EstimatorBarsConfig(_Strict):
    """What ``twin fly --check`` and ``twin legs check`` (each seed) hold the velocity estimator
    to over the flight's walking part (``twin.flights.estimator_check``): its mean NEES and
    mean NIS inside their two-sided chi-square intervals, its RMSE and lag under their bars."""

    interval_probability: Annotated[float, Field(gt=0.0, lt=1.0)]
    velocity_rmse_mps: _Pos  # forward velocity, over the window
    velocity_lag_ms: _Pos  # |lag| at most (the shift that best aligns estimate and truth)


class BarsConfig(_Strict):
    """What ``twin fly --check`` holds a flight to, and ``twin legs check`` a walking policy."""

    velocity_rmse_mps: _Pos  # the estimator's forward-velocity RMSE over the whole flight
    estimator: EstimatorBarsConfig
    walking: WalkingBarsConfig
    range: RangeBarsConfig
    gait: GaitBarsConfig


class TwinConfig(_Strict):
    files: FilesConfig
    coupling: CouplingConfig
    rates: RatesConfig
    policy: PolicyLoopConfig
    # gains of aero.yaml's vehicle.controller that the twin flies with instead, by section
    # (validated against aero's model once merged)
    flight_controller: dict[str, dict[str, Any]] = {}
    # the legs' servo settings the twin's robot runs with instead of legs.yaml's (validated
    # against the legs' servo section once merged): the servos' holding gain (the ICS
    # "stretch", issue 9) is set on the robot, not a property of the servo model, and the
    # position readout the measured loop reads (the paper's model reads its joints exactly)
    servo: dict[str, Any] = {}
    autopilot: AutopilotConfig
    bars: BarsConfig


@dataclass(frozen=True)
class Setup:
    """Everything one twin run needs, validated and consistent."""

    twin: TwinConfig
    aero: AeroConfig
    legs: LegsConfig
    estimation: EstimationFile
    scenario: Scenario
    policy_path: Path
    source: Path  # the twin's config file
    # the legs file as written, without the robot's servo settings: the paper's env
    # (`twin legs eval`, `twin legs check`'s paper env, training's paper_envs)
    paper_legs: LegsConfig

    @property
    def substeps(self) -> int:
        """MuJoCo's physics steps per tick of the robot (its autopilot, force model and
        onboard loop: ``rates.autopilot_hz``); a whole number or bad input."""
        hz = self.twin.rates.autopilot_hz
        return 1 if hz is None else divider(hz, self.aero.dt_us, "rates.autopilot_hz", self.source)

    @property
    def dt_us(self) -> int:
        """The robot's tick (us): the physics step times :attr:`substeps`."""
        return self.aero.dt_us * self.substeps

    def ticks(self, rate_hz: float, what: str) -> int:
        """The robot's ticks per period of a loop at ``rate_hz``; a whole number or bad input."""
        return divider(rate_hz, self.dt_us, what, self.source)

    def reference(self, dt_s: float) -> Reference:
        """The scenario's reference at ``dt_s`` for this robot: at the ride height, the
        walking segments at the walking mode's rig height."""
        tw = self.twin
        return reference(
            self.scenario, tw.coupling.ride_height_m, dt_s, tw.autopilot.walk_height_offset_m()
        )


def load_setup(path: Path | None = None, *, scenario: Path | None = None) -> Setup:
    """Read ``configs/twin.yaml`` (or ``path``) and the files it names; ``scenario`` overrides
    the one it names."""
    path = Path(path) if path is not None else default_config("twin.yaml")
    twin_cfg = load(path, TwinConfig)
    base = path.parent
    files = twin_cfg.files
    aero_file = load(base / files.aero, AeroFile)
    paper_legs = legs_cfg = load(base / files.legs, LegsConfig)
    estimation = load_estimation(base / files.estimation)
    scenario_path = Path(scenario) if scenario is not None else base / files.scenario
    scen = load(scenario_path, Scenario)
    policy = Path(files.policy)
    policy = policy if policy.is_absolute() else REPO_ROOT / policy
    if not policy.is_file():
        raise InputError(f"{path}: files.policy: {policy} not found")
    aero = aero_file.vehicle
    if twin_cfg.flight_controller:
        data = aero.model_dump()
        for section, values in twin_cfg.flight_controller.items():
            if section not in data["controller"]:
                raise InputError(
                    f"{path}: flight_controller.{section}: not a section of vehicle.controller"
                    f" ({', '.join(data['controller'])})"
                )
            data["controller"][section] |= values
        aero = validate(data, AeroConfig, f"{path} (flight_controller over {base / files.aero})")
    if twin_cfg.servo:
        data = legs_cfg.model_dump()
        unknown = set(twin_cfg.servo) - set(data["servo"])
        if unknown:
            raise InputError(
                f"{path}: servo.{sorted(unknown)[0]}: not a key of the legs' servo section"
                f" ({', '.join(data['servo'])})"
            )
        data["servo"] |= twin_cfg.servo
        legs_cfg = validate(data, LegsConfig, f"{path} (servo over {base / files.legs})")
    legs_dt_us = legs_cfg.sim.physics_dt_s * 1e6
    if abs(legs_dt_us - aero.dt_us) > 1e-6:
        raise InputError(
            f"{base / files.legs}: sim.physics_dt_s: {legs_cfg.sim.physics_dt_s:g} s differs from "
            f"the quadrotor's physics step {aero.dt_us} us ({base / files.aero}: "
            "vehicle.physics_rate_hz); the engines run in lockstep"
        )
    setup = Setup(twin_cfg, aero, legs_cfg, estimation, scen, policy, path, paper_legs)
    return setup


def with_physics_rate(setup: Setup, rate_hz: int) -> Setup:
    """The same set-up with both engines at ``rate_hz`` (to measure the coupling step)."""
    aero = validate(
        setup.aero.model_dump() | {"physics_rate_hz": rate_hz}, AeroConfig, "physics rate"
    )
    sim = setup.legs.sim.model_copy(update={"physics_dt_s": 1.0 / rate_hz})
    legs = setup.legs.model_copy(update={"sim": sim})
    return dataclasses.replace(setup, aero=aero, legs=legs)


def with_autopilot_rate(setup: Setup, rate_hz: float | None) -> Setup:
    """The same set-up with ``rates.autopilot_hz`` at ``rate_hz`` (None: the physics rate,
    the engines in lockstep: an autopilot outside the twin, ArduPilot's SITL, steps it)."""
    rates = setup.twin.rates.model_copy(update={"autopilot_hz": rate_hz})
    return dataclasses.replace(setup, twin=setup.twin.model_copy(update={"rates": rates}))
