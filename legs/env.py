"""``PseudoLocomotion-v0``: the paper's leg-training task as a Gymnasium env.

Physics lives in :mod:`legs.model`, the body motion in :mod:`legs.motion`, the reward in
:mod:`legs.reward`; this module holds only the task.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import yaml
from pydantic import ValidationError

from legs.config import GaitClockConfig, LegsConfig
from legs.metrics import similarity_stride_m
from legs.model import JOINTS, LegModel
from legs.motion import BodyMotion, make_motion
from legs.reward import reward_terms, reward_terms_mean

DEFAULT_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "legs.yaml"


def default_config() -> LegsConfig:
    """``configs/legs.yaml``, for ``gymnasium.make`` without a config (the CLI loads its own)."""
    return LegsConfig.model_validate(yaml.safe_load(DEFAULT_CONFIG.read_text()))


# the body state a policy may observe (``paper+body``, ``extended+body``): hip height minus
# the ride height (m), vertical speed (m/s, up), pitch (rad, nose up), pitch rate (rad/s),
# heading error (rad, the heading less the one the vehicle is asked to hold, clockwise seen
# from above, as NED's yaw) and yaw rate (rad/s, FRD); bounds beyond any state a coupled
# episode survives (twin/envs/coupled.py ends it on a fall).  The heading matters as much as the
# pitch: a stance foot's friction acts 6 cm beside the body's centre line, and a gait's yaw
# moment (0.8 N m rms measured for one policy trained without it) is beyond the rotors' yaw
# authority (about 0.28 N m at hover), so the vehicle cannot hold its heading for the legs
BODY_STATE = (
    "hip_height_error_m",
    "vertical_speed_mps",
    "pitch_rad",
    "pitch_rate_radps",
    "heading_error_rad",
    "yaw_rate_radps",
)
BODY_LOW = np.array([-0.3, -2.0, -np.pi / 2, -10.0, -np.pi, -10.0], dtype=np.float32)
BODY_HIGH = -BODY_LOW
# the gait clock a policy may observe (``+clock``): the sine and cosine of its phase
# (configs/legs.yaml, env.gait_clock), a cycle a turn
CLOCK = ("clock_sin", "clock_cos")
OBSERVATIONS = tuple(
    f"{base}{body}{clock}"
    for clock in ("", "+clock")
    for body in ("", "+body")
    for base in ("paper", "extended")
)


def observation_parts(kind: str) -> tuple[str, bool, bool]:
    """An observation kind (:data:`OBSERVATIONS`) as its base (``paper`` or ``extended``),
    whether it has the body state (``+body``) and whether it has the gait clock (``+clock``)."""
    if kind not in OBSERVATIONS:
        raise ValueError(f"observation must be one of {', '.join(OBSERVATIONS)}, not {kind!r}")
    base, *extra = kind.split("+")
    return base, "body" in extra, "clock" in extra


def observation_name(base: str, body_state: bool, clock: bool = False) -> str:
    """The kind :func:`observation_parts` splits (``extended+body+clock``, ...)."""
    return f"{base}{'+body' if body_state else ''}{'+clock' if clock else ''}"


def check_policy_clock(meta: dict, cfg: LegsConfig) -> None:
    """``ValueError`` (one line) if a policy's export meta records a gait clock
    (``gait_clock``) whose phase runs otherwise than the legs config's ``env.gait_clock``,
    which would run it.  The duty (and its schedule) is the reward's pattern on that phase,
    not what the policy observes: a policy flies on a clock of another duty.  The stand below a
    speed the policy observes (the clock reads (0, 0) there): it must match."""
    theirs = meta.get("gait_clock")
    if theirs is None or not observation_parts(meta.get("observation", "paper"))[2]:
        return
    ours = cfg.env.gait_clock

    def phase_of(gc: GaitClockConfig) -> dict:
        return gc.model_dump(exclude={"duty", "duty_by_speed"})

    try:
        same = ours is not None and phase_of(GaitClockConfig.model_validate(theirs)) == phase_of(
            ours
        )
    except ValidationError:
        same = False  # (a clock this code does not know)
    if not same:
        raise ValueError(
            f"the policy was trained on the gait clock {theirs}, the legs config's "
            f"env.gait_clock is {None if ours is None else ours.model_dump()}"
        )


class Observation:
    """What the policy sees and how its action maps to servo targets: one definition for the
    env and for the twin, which runs the same policy on the estimated velocity.

    ``paper``: body velocity (m/s) and the four joint angles (rad).  ``extended`` adds the joint
    velocities over the servo's no-load speed and the previous action.  ``+body`` appends the
    body state (:data:`BODY_STATE`), which the caller must give: the coupled env
    (``PseudoLocomotionCoupled-v0``) measures it; in this env's body, at constant height and
    level, it is zero.  ``+clock`` appends the gait clock (:data:`CLOCK`) at the policy step
    the caller gives, counted from its first (:meth:`clock_phase`).  Values are clipped to
    ``low``/``high``.

    The joint angles are read as the servos report them: with the servos' position noise
    (``servo.position_noise_rad``) drawn from ``rng`` when one is set (the owner's seeded
    stream, set at each reset); without one, exactly (a model's own angles: the shadow's).
    """

    def __init__(self, cfg: LegsConfig, kind: str, legs: LegModel):
        base, self.body_state, self.clock = observation_parts(kind)
        self.kind = kind
        self.clock_hz = 0.0  # a fixed clock's frequency
        self._similarity = False  # or the cadence of dynamic similarity at the body's speed
        self._gait_clock: GaitClockConfig | None = None  # a similarity clock: share, rest
        self._stand_below_mps = 0.0  # below this walking command the clock reads a stand
        if self.clock:
            gc = cfg.env.gait_clock
            if gc is None:
                raise ValueError(f"a {kind!r} observation needs the legs' env.gait_clock")
            self._similarity = gc.cadence == "similarity"
            self.clock_hz = gc.frequency_hz or 0.0
            self._gait_clock = gc
            self._stand_below_mps = gc.stand_below_mps
        self._hip_height_m = cfg.model.hip_height_m
        # a similarity clock's phase and frequency at the last policy steps built (the phase
        # runs on with each step's speed): {step: (phase, frequency_hz)}
        self._clock_steps: dict[int, tuple[float, float]] = {}
        self._policy_dt_s = cfg.sim.policy_dt_s
        self.legs = legs
        lo, hi = legs.joint_low, legs.joint_high
        self._act_mid, self._act_half = (hi + lo) / 2, (hi - lo) / 2
        obs_lo = [0.0, *lo]
        obs_hi = [cfg.env.body_motion.v_max_mps, *hi]
        if base == "extended":
            n = len(JOINTS)
            # Joint speed over no-load speed: at most 1 in steady motion, a bit more in transients.
            obs_lo += [-2.0] * n + [-1.0] * n
            obs_hi += [2.0] * n + [1.0] * n
        if self.body_state:
            obs_lo += BODY_LOW.tolist()
            obs_hi += BODY_HIGH.tolist()
        if self.clock:
            obs_lo += [-1.0] * len(CLOCK)
            obs_hi += [1.0] * len(CLOCK)
        self.low = np.array(obs_lo, dtype=np.float32)
        self.high = np.array(obs_hi, dtype=np.float32)
        self._omega0 = cfg.servo.no_load_speed_rad_s
        self._readout_noise_rad = cfg.servo.position_noise_rad
        self.rng: np.random.Generator | None = None

    def joint_angles(self) -> np.ndarray:
        """The joint angles as the servos report them (the class's note)."""
        q = self.legs.joint_angles()
        if self.rng is None or self._readout_noise_rad == 0.0:
            return q
        return q + self._readout_noise_rad * self.rng.standard_normal(len(q))

    def clock_phase(self, step: int) -> float:
        """The gait clock's phase (cycles, in [0, 1)) at policy step ``step`` (0: the first;
        a similarity clock's: one of the last two steps built, or a later one)."""
        return self.clock_at(step)[0]

    def clock_at(self, step: int) -> tuple[float, float]:
        """The gait clock's phase (cycles, in [0, 1)) at policy step ``step`` and its
        frequency over that step (Hz): a fixed clock's at any step; a similarity clock's at
        one of the last two steps built (:meth:`build` sets the step's frequency from its
        speed), or a later one (its frequency then unknown, 0): the next, or one after steps
        the policy did not run (a flight's standing), the phase held since the last."""
        if not self._similarity:
            return (step * self._policy_dt_s * self.clock_hz) % 1.0, self.clock_hz
        if step == 0:
            return self._clock_steps.get(0, (0.0, 0.0))
        if step in self._clock_steps:
            return self._clock_steps[step]
        last = max(self._clock_steps, default=-1)
        if last < 0:
            return 0.0, 0.0  # the policy's first step of a flight that began standing
        if step > last:
            # the next step, or a later one after steps the policy did not run (the legs
            # stood, `twin fly`'s stand segments): the clock stood still with them
            phase, hz = self._clock_steps[last]
            return (phase + self._policy_dt_s * hz) % 1.0, 0.0
        raise ValueError(f"the gait clock at step {step}: it has run to {last}")

    @property
    def similarity_clock(self) -> bool:
        """Whether the clock runs at the cadence of dynamic similarity (its speed matters)."""
        return self._similarity

    def similarity_cadence_hz(self, speed_mps: float) -> float:
        """A similarity clock's frequency at ``speed_mps``: the speed over dynamic similarity's
        stride, or the clock's share of it at that speed (0 at rest)."""
        if speed_mps <= 0.0:
            return 0.0
        gc = self._gait_clock
        share = 1.0 if gc is None else gc.stride_share_at(speed_mps)
        stride = share * similarity_stride_m(speed_mps, self._hip_height_m)
        return speed_mps / stride

    def build(
        self,
        v_body_mps: float,
        prev_action: np.ndarray,
        body: np.ndarray | None = None,
        step: int | None = None,
        cadence_speed_mps: float | None = None,
    ) -> np.ndarray:
        """The observation from the body velocity and the legs' joint sensors now; ``body``:
        the body state, required by a ``+body`` observation (a loop that cannot measure it
        must not run such a policy on made-up values); ``step``: the policy step now (0: the
        first), required by a ``+clock`` observation; ``cadence_speed_mps``: the speed a
        similarity clock's step runs at (the walking command, where the caller has one: an
        estimate's noise at rest would run the clock; default ``v_body_mps``)."""
        parts = [[v_body_mps], self.joint_angles()]
        if self.kind.startswith("extended"):
            parts += [self.legs.joint_velocities() / self._omega0, prev_action]
        if self.body_state:
            if body is None:
                raise ValueError(f"a {self.kind!r} observation needs the body state")
            parts.append(body)
        if self.clock:
            if step is None:
                raise ValueError(f"a {self.kind!r} observation needs the policy step")
            phase = 0.0 if step == 0 else self.clock_phase(step)  # (a new episode's first)
            # the step's speed (clipped to the policy's range)
            v = v_body_mps if cadence_speed_mps is None else cadence_speed_mps
            v = min(max(v, float(self.low[0])), float(self.high[0]))
            if self._similarity:
                if v <= 0.0:  # at rest the clock stands still: held, or at a double support
                    phase = self._gait_clock.rest_phase(phase)
                # the step's frequency from its speed
                steps = {k: x for k, x in self._clock_steps.items() if k == step - 1}
                steps[step] = (phase, self.similarity_cadence_hz(v))
                self._clock_steps = steps
            turn = 2.0 * np.pi * phase
            # below the stand speed the clock reads (0, 0), a stand, whatever its phase: the
            # pattern the reward asks for there is both feet down (GaitClockConfig.duty_at)
            stand = v < self._stand_below_mps
            parts.append([0.0, 0.0] if stand else [np.sin(turn), np.cos(turn)])
        return np.clip(np.concatenate(parts).astype(np.float32), self.low, self.high)

    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """Normalised action in [-1, 1] to servo target angles (rad)."""
        return self._act_mid + self._act_half * np.clip(action, -1.0, 1.0)

    def targets_to_action(self, targets_rad: np.ndarray) -> np.ndarray:
        """The normalised action that commands ``targets_rad``."""
        return np.clip((targets_rad - self._act_mid) / self._act_half, -1.0, 1.0)


class PseudoLocomotionEnv(gym.Env):
    """Make the legs of a flying biped look like they walk (paper, Sec. II.B and III.A).

    **Description.** A body (the quadrotor) slides along x at constant height with a velocity
    given by a body-motion source (by default the paper's Algorithm 2). Two 2-DOF legs hang from
    it, hip and knee servos on parallel axes in the sagittal plane, knees bending backwards like a
    bird's. The policy, at 20 Hz, sets the servo targets so that the foot on the ground stands
    still while the body moves.

    **Action space.** ``Box(-1, 1, (4,))``: servo targets, mapped linearly onto the joint range
    (-1 to 1.5 rad, so an action of 0 is 0.25 rad). Order: hip_L, knee_L, hip_R, knee_R.

    **Observation space** (``observation="paper"``, the paper's state):

    ===== ============================= =====
    index meaning                       unit
    ===== ============================= =====
    0     body forward velocity now     m/s
    1-4   joint angles hip_L, knee_L,   rad
          hip_R, knee_R
    ===== ============================= =====

    The velocity is the body's at the observation instant, i.e. during the step just ended; the
    source's next value takes effect in the next step, so the policy gets no preview that the
    real robot's motion-capture estimate could not give.

    ``observation="extended"`` appends 5-8: joint velocities over the servo's no-load speed
    (dimensionless), and 9-12: the previous action. Both are available on the real robot (the
    servos report their angle; the previous command is known). ``paper+body`` and
    ``extended+body`` append the body state of ``PseudoLocomotionCoupled-v0`` (hip height
    error, vertical speed, pitch, pitch rate), here always 0: this body neither rises nor
    turns.  ``+clock`` appends the gait clock (``env.gait_clock``: the sine and cosine of its
    phase, 0 at reset).  Values are clipped to the bounds.

    **Rewards.** Algorithm 1 of the paper, with ``alpha``, ``beta``, ``epsilon`` from config;
    ``info`` carries the terms ``alive``, ``foot_speed``, ``no_support`` (their sum is the
    reward). Foot speed is the norm of the world-frame velocity of the foot arc's centre (it
    differs from the contact point's slip by the rolling term omega * r, at most ~1.5 mm/s for
    the 0.75 mm arc); a foot is in contact when the ground pushes on it.
    ``reward_sampling="instant"`` (the paper) scores the state at the end of the policy step;
    ``"interval"`` averages the same terms over its physics steps.

    **Starting state.** Body at rest at x = 0; joints at 0 rad (the zero posture, feet on the
    ground) plus uniform noise of ``reset_noise_rad``.

    **Episode end.** Never terminates; truncated by ``TimeLimit`` after ``env.episode_steps`` (the
    paper's 500) at registration.

    **Info.** ``alive``, ``foot_speed``, ``no_support``, ``v_body_mps``, ``body_x_m``,
    ``contact`` (left, right), ``foot_speed_mps`` (left, right), ``foot_vel_mps`` (2 x 3).
    With ``record_substeps=True`` also ``substeps``: per physics step ``foot_pos_m`` (n, 2, 3),
    ``foot_vel_mps`` (n, 2, 3), ``contact`` (n, 2), ``body_x_m`` (n,), row i being the state
    at the start of physics step i of the policy step.

    **Arguments** (keyword-only): ``config`` (a :class:`LegsConfig`, default
    ``configs/legs.yaml``), ``body_motion`` (a :class:`BodyMotion`, default from config),
    ``observation`` and ``reward_sampling`` (override the config), ``record_substeps``.

    **Version history.** v0: first version.
    """

    metadata = {"render_modes": [], "render_fps": 20}  # video comes with the twin (`twin fly`)

    def __init__(
        self,
        *,
        config: LegsConfig | None = None,
        body_motion: BodyMotion | None = None,
        observation: str | None = None,
        reward_sampling: str | None = None,
        record_substeps: bool = False,
    ):
        self.cfg = config if config is not None else default_config()
        env_cfg = self.cfg.env
        self.legs = LegModel(self.cfg)
        self.motion = body_motion if body_motion is not None else make_motion(env_cfg.body_motion)
        self.observation_kind = observation or env_cfg.observation
        self.reward_sampling = reward_sampling or env_cfg.reward_sampling
        if self.reward_sampling not in ("instant", "interval"):
            raise ValueError("reward_sampling must be 'instant' or 'interval'")
        self.record_substeps = record_substeps
        self.frame_skip = self.cfg.sim.frame_skip
        self.dt = self.cfg.sim.policy_dt_s

        self.obs = Observation(self.cfg, self.observation_kind, self.legs)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(len(JOINTS),), dtype=np.float32)
        self.observation_space = gym.spaces.Box(self.obs.low, self.obs.high)
        self._rcfg = env_cfg.reward
        self._sensor_buf = np.zeros((self.frame_skip, self.legs.model.nsensordata))
        self._x_buf = np.zeros(self.frame_skip)
        self._prev_action = np.zeros(len(JOINTS))
        self._zero_body = np.zeros(len(BODY_STATE))
        self._v = 0.0
        self._step = 0  # policy steps since reset: the gait clock's count

    # --- task -------------------------------------------------------------------------------
    def action_to_targets(self, action: np.ndarray) -> np.ndarray:
        """Normalised action in [-1, 1] to servo target angles (rad)."""
        return self.obs.action_to_targets(action)

    def _get_obs(self) -> np.ndarray:
        # the body state of this body: at the ride height, level, no vertical motion
        body = self._zero_body if self.obs.body_state else None
        return self.obs.build(self.legs.body_velocity(), self._prev_action, body, self._step)

    def _get_rew(self, v_body: float) -> dict[str, float]:
        r = self._rcfg
        kw = {"alpha": r.alpha, "beta": r.beta, "epsilon": r.epsilon}
        if self.reward_sampling == "interval":
            s = self.legs.idx
            vel = self._sensor_buf[:, s.s_foot_vel].reshape(-1, 2, 3)
            touch = self._sensor_buf[:, s.s_touch] > 0.0
            return reward_terms_mean(v_body, touch, np.linalg.norm(vel, axis=2), **kw)
        speed = np.linalg.norm(self.legs.foot_velocities(), axis=1)
        return reward_terms(v_body, self.legs.foot_contacts(), speed, **kw)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        # the servos' readout noise from a child of the episode's stream: the other draws
        # stay as they were without it
        self.obs.rng = self.np_random.spawn(1)[0]
        noise = self.cfg.env.reset_noise_rad
        q0 = self.np_random.uniform(-noise, noise, size=len(JOINTS))
        self.legs.reset(q0)
        self._prev_action = self.obs.targets_to_action(q0)
        self._v = self.motion.reset(self.np_random)
        self._step = 0
        return self._get_obs(), self._info_now()

    def step(self, action: np.ndarray):
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        m, d, legs = self.legs.model, self.legs.data, self.legs
        d.ctrl[:] = self.action_to_targets(action)
        v_body = self._v
        legs.set_body_velocity(v_body)
        # Hot loop: views and the step function bound once (attribute look-ups cost ~10 %).
        buf, xbuf, qx = self._sensor_buf, self._x_buf, legs.idx.base_qpos
        qpos, sensordata, mj_step = d.qpos, d.sensordata, mujoco.mj_step
        for i in range(self.frame_skip):
            xbuf[i] = qpos[qx]
            mj_step(m, d)
            buf[i] = sensordata  # computed by mj_step from the state it started from
        # Sensors, contacts and accelerations of the state the step ended in, for obs and info.
        mujoco.mj_forward(m, d)
        terms = self._get_rew(v_body)
        reward = float(sum(terms.values()))
        self._prev_action = action
        self._v = self.motion.step(self.np_random)
        self._step += 1
        info = self._info_now() | terms
        if self.record_substeps:
            s = legs.idx
            info["substeps"] = {
                "foot_pos_m": buf[:, s.s_foot_pos].reshape(-1, 2, 3).copy(),
                "foot_vel_mps": buf[:, s.s_foot_vel].reshape(-1, 2, 3).copy(),
                "contact": buf[:, s.s_touch] > 0.0,
                "body_x_m": xbuf.copy(),
            }
        return self._get_obs(), reward, False, False, info

    def _info_now(self) -> dict[str, Any]:
        vel = self.legs.foot_velocities()
        return {
            "v_body_mps": self.legs.body_velocity(),
            "body_x_m": self.legs.body_x(),
            "contact": self.legs.foot_contacts(),
            "foot_vel_mps": vel,
            "foot_speed_mps": np.linalg.norm(vel, axis=1),
        }
