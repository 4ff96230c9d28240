"""Domain randomisation of the coupled plant: figures drawn at each reset from the ranges in
``configs/train_coupled.yaml`` (``randomisation``), written into the plant's MuJoCo model, and
the mocap model's and the quadrotor's config (wind, turbulence) for the episode.  Off, every
figure is its nominal value, restored at every reset.
"""

from __future__ import annotations

import mujoco
import numpy as np

from aero.config import AeroConfig
from legs.model import JOINTS
from twin.cosim.plant import Plant
from twin.envs.config import RandomisationConfig, Range
from twin.onboard.mocap import MocapConfig

_LEG_BODIES = ("thigh_L", "shin_L", "thigh_R", "shin_R")


class Randomiser:
    """Draws an episode's figures into ``plant.model`` and gives the episode's mocap config.
    :attr:`MODEL_FIELDS`: the MuJoCo model's fields it writes (a batch of robots gives each
    its own, ``twin.robot_batch``).

    Scales apply to the nominal model as compiled (so draws never compound); the stall torque
    scales the servo's force limit and its joint damping together (the damping is stall torque
    over no-load speed, legs/config.py, so the no-load speed stays the datasheet's).  Leg and
    airframe masses scale their inertias with them.  The autopilot is not told: it flies the
    nominal mass, as a real one would.
    """

    MODEL_FIELDS = (
        "actuator_gainprm",
        "actuator_biasprm",
        "actuator_dynprm",
        "actuator_forcerange",
        "dof_damping",
        "body_mass",
        "body_inertia",
        "geom_friction",
    )

    def __init__(
        self, cfg: RandomisationConfig, plant: Plant, mocap: MocapConfig, *, enabled: bool
    ):
        self.cfg = cfg
        self.enabled = enabled
        self.mocap_nominal = mocap
        self.aero_nominal = plant.aero_config
        self.model = m = plant.model
        self._dt_s = plant.dt_s
        s = plant.idx.servos
        self._servos = np.arange(s.start, s.stop)
        adr = plant.legs.idx.joint_qvel
        self._servo_dofs = np.asarray(adr)
        self._legs = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in _LEG_BODIES]
        )
        self._airframe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "airframe")
        self._feet_and_floor = np.flatnonzero(m.geom_contype > 0)
        self._nominal = {
            "gainprm": m.actuator_gainprm[self._servos, 0].copy(),
            "biasprm": m.actuator_biasprm[self._servos, 1].copy(),
            "dynprm": m.actuator_dynprm[self._servos, 0].copy(),
            "forcerange": m.actuator_forcerange[self._servos].copy(),
            "damping": m.dof_damping[self._servo_dofs].copy(),
            "mass": m.body_mass.copy(),
            "inertia": m.body_inertia.copy(),
            "friction": m.geom_friction[self._feet_and_floor, 0].copy(),
        }
        self.last: dict[str, float] = {}
        assert len(self._servos) == len(JOINTS)

    def draw(self, rng: np.random.Generator) -> tuple[MocapConfig, AeroConfig]:
        """Set the episode's figures (nominal when off) and return its mocap config and the
        quadrotor's (wind, turbulence and its seed).  Draws a fixed number of random numbers
        whether on or off, so that a seed gives the same task stream either way."""
        c, n, m = self.cfg, self._nominal, self.model
        u = rng.random(11)  # one per range, used only when on, and the wind's direction
        jsbsim_seed = int(rng.integers(0, 2**31 - 1))
        on = self.enabled and c.enabled

        def pick(k: int, r: Range, nominal: float) -> float:
            if not (on and r.enabled):
                return nominal
            return r.low + float(u[k]) * (r.high - r.low)

        kp = pick(0, c.servo_kp_scale, 1.0)
        stall = pick(1, c.servo_stall_torque_scale, 1.0)
        lag = pick(2, c.servo_lag_scale, 1.0)
        leg_mass = pick(3, c.leg_mass_scale, 1.0)
        air_mass = pick(4, c.airframe_mass_scale, 1.0)
        friction = pick(5, c.friction_scale, 1.0)
        nom = self.mocap_nominal
        latency = pick(6, c.mocap_latency_s, nom.latency_s)
        noise = pick(7, c.mocap_noise_std_m, nom.position_noise_std_m)
        wind = pick(8, c.wind_speed_mps, 0.0)
        turbulence = pick(9, c.turbulence_wind_at_6m_mps, 0.0)
        heading = 2.0 * np.pi * float(u[10])
        # the mocap's latency on the master clock: whole physics steps
        latency = round(latency / self._dt_s) * self._dt_s
        latency = round(latency * 1e6) / 1e6

        s = self._servos
        m.actuator_gainprm[s, 0] = n["gainprm"] * kp
        m.actuator_biasprm[s, 1] = n["biasprm"] * kp
        m.actuator_dynprm[s, 0] = n["dynprm"] * lag
        m.actuator_forcerange[s] = n["forcerange"] * stall
        m.dof_damping[self._servo_dofs] = n["damping"] * stall
        m.body_mass[:] = n["mass"]
        m.body_inertia[:] = n["inertia"]
        m.body_mass[self._legs] *= leg_mass
        m.body_inertia[self._legs] *= leg_mass
        m.body_mass[self._airframe] *= air_mass
        m.body_inertia[self._airframe] *= air_mass
        m.geom_friction[self._feet_and_floor, 0] = n["friction"] * friction
        self.last = {
            "servo_kp_scale": kp,
            "servo_stall_torque_scale": stall,
            "servo_lag_scale": lag,
            "leg_mass_scale": leg_mass,
            "airframe_mass_scale": air_mass,
            "friction_scale": friction,
            "mocap_latency_s": latency,
            "mocap_noise_std_m": noise,
            "wind_speed_mps": wind,
            "turbulence_wind_at_6m_mps": turbulence,
        }
        mocap = nom
        if latency != nom.latency_s or noise != nom.position_noise_std_m:
            mocap = nom.model_copy(update={"latency_s": latency, "position_noise_std_m": noise})
        aero = self.aero_nominal
        if wind > 0.0 or turbulence > 0.0:
            w = aero.wind
            steady = (
                w.steady_ned_mps[0] + wind * float(np.cos(heading)),
                w.steady_ned_mps[1] + wind * float(np.sin(heading)),
                w.steady_ned_mps[2],
            )
            turb = w.turbulence
            if turbulence > 0.0:
                turb = turb.model_copy(update={"kind": "milspec", "wind_at_6m_mps": turbulence})
            wind_cfg = w.model_copy(update={"steady_ned_mps": steady, "turbulence": turb})
            aero = aero.model_copy(update={"wind": wind_cfg, "seed": jsbsim_seed})
        return mocap, aero
