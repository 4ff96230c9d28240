"""The MJCF leg model, built from ``configs/legs.yaml``, and physically named accessors into it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from legs.config import LegsConfig

MODEL_DIR = Path(__file__).parent / "models"
SIDES = ("L", "R")  # left (+y), right (-y)
JOINTS = ("hip_L", "knee_L", "hip_R", "knee_R")  # order of observations and actions


def mjcf(cfg: LegsConfig) -> str:
    """The model as MJCF text: the templates in ``legs/models/`` filled from the config."""
    m, s = cfg.model, cfg.servo
    lean, L = m.zero_posture_lean_rad, m.link_length_m
    knee_x, knee_z = -L * math.sin(lean), -L * math.cos(lean)  # thigh leans back
    foot_x, foot_z = L * math.sin(lean), -L * math.cos(lean)  # shin leans forward
    leg_tpl = (MODEL_DIR / "leg.xml").read_text()
    legs = "".join(
        leg_tpl.format(
            side=side,
            y=m.hip_half_spacing_m if side == "L" else -m.hip_half_spacing_m,
            knee_x=knee_x,
            knee_z=knee_z,
            foot_x=foot_x,
            foot_z=foot_z,
            thigh_mass=m.thigh_link_mass_kg,
            shin_mass=m.shin_link_mass_kg,
            servo_mass=m.servo_mass_kg,
            link_radius_m=m.link_radius_m,
            touch_site_r=cfg.contact.touch_site_radius_m,
        )
        for side in SIDES
    )
    actuators = "\n".join(
        f'    <position name="{j}" class="servo" joint="{j}" kp="{s.kp_of(j)}"/>' for j in JOINTS
    )
    sensors = "\n".join(
        [f'    <jointpos name="{j}_pos" joint="{j}"/>' for j in JOINTS]
        + [f'    <jointvel name="{j}_vel" joint="{j}"/>' for j in JOINTS]
        + [
            f'    <framelinvel name="foot_{sd}_vel" objtype="site" objname="foot_{sd}"/>'
            for sd in SIDES
        ]
        + [
            f'    <framepos name="foot_{sd}_pos" objtype="site" objname="foot_{sd}"/>'
            for sd in SIDES
        ]
        + [f'    <touch name="foot_{sd}_touch" site="foot_{sd}"/>' for sd in SIDES]
    )
    return (
        (MODEL_DIR / "legs.xml")
        .read_text()
        .format(
            physics_dt_s=cfg.sim.physics_dt_s,
            impratio=cfg.contact.impratio,
            friction=cfg.contact.friction,
            solref=f"{cfg.contact.solref_timeconst_s} {cfg.contact.solref_dampratio}",
            link_radius_m=m.link_radius_m,
            joint_lo=m.joint_range_rad[0],
            joint_hi=m.joint_range_rad[1],
            servo_damping=s.damping_nms_per_rad,
            servo_stall=s.stall_torque_nm,
            servo_lag=s.response_lag_s,
            foot_radius_m=m.foot_radius_m,
            hip_height_m=m.hip_height_m,
            hip_half_spacing_m=m.hip_half_spacing_m,
            base_armature=m.base_slide_armature_kg,
            base_mass=m.connector_mass_kg + 2 * m.servo_mass_kg,
            legs=legs,
            actuators=actuators,
            sensors=sensors,
        )
    )


@dataclass(frozen=True)
class _Index:
    """Addresses into qpos/qvel/sensordata, resolved once by name."""

    base_qpos: int
    base_qvel: int
    joint_qpos: np.ndarray
    joint_qvel: np.ndarray
    s_joint_pos: slice
    s_joint_vel: slice
    s_foot_vel: slice  # (vx, vy, vz) left, then right
    s_foot_pos: slice
    s_touch: slice  # left, right


def _sensor_slice(model: mujoco.MjModel, first: str, count: int) -> slice:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, first)
    adr = int(model.sensor_adr[sid])
    dim = int(model.sensor_dim[sid])
    return slice(adr, adr + dim * count)


class LegModel:
    """A compiled leg model with its data and accessors named for what they mean.

    ``model`` is the paper's model built from ``cfg`` by default; the twin passes its own
    compilation of the same template (a free base held to the quadrotor), whose leg joints,
    actuators and sensors carry the same names.  The body accessors need the paper's slide
    joint ``base_x``; without it ``idx.base_qpos`` is -1 and they are not for use.
    """

    def __init__(self, cfg: LegsConfig, model: mujoco.MjModel | None = None):
        self.cfg = cfg
        self.model = mujoco.MjModel.from_xml_string(mjcf(cfg)) if model is None else model
        self.data = mujoco.MjData(self.model)
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in JOINTS]
        base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "base_x")
        self.idx = _Index(
            base_qpos=int(m.jnt_qposadr[base]) if base >= 0 else -1,
            base_qvel=int(m.jnt_dofadr[base]) if base >= 0 else -1,
            joint_qpos=np.array([m.jnt_qposadr[j] for j in jid]),
            joint_qvel=np.array([m.jnt_dofadr[j] for j in jid]),
            s_joint_pos=_sensor_slice(m, "hip_L_pos", 4),
            s_joint_vel=_sensor_slice(m, "hip_L_vel", 4),
            s_foot_vel=_sensor_slice(m, "foot_L_vel", 2),
            s_foot_pos=_sensor_slice(m, "foot_L_pos", 2),
            s_touch=_sensor_slice(m, "foot_L_touch", 2),
        )
        self.joint_low, self.joint_high = (np.array(v) for v in zip(*m.jnt_range[jid], strict=True))

    # --- state ------------------------------------------------------------------------------
    def reset(self, joint_angles_rad: np.ndarray | None = None) -> None:
        """Zero posture (or the given angles), base at x = 0 and at rest."""
        mujoco.mj_resetData(self.model, self.data)
        if joint_angles_rad is not None:
            self.data.qpos[self.idx.joint_qpos] = joint_angles_rad
            self.data.ctrl[: len(JOINTS)] = joint_angles_rad
            self.data.act[:] = joint_angles_rad  # servo filter starts at the pose
        mujoco.mj_forward(self.model, self.data)

    def set_body_velocity(self, v_mps: float) -> None:
        self.data.qvel[self.idx.base_qvel] = v_mps

    def body_x(self) -> float:
        return float(self.data.qpos[self.idx.base_qpos])

    def body_velocity(self) -> float:
        return float(self.data.qvel[self.idx.base_qvel])

    def joint_angles(self) -> np.ndarray:
        return self.data.sensordata[self.idx.s_joint_pos].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.sensordata[self.idx.s_joint_vel].copy()

    def foot_velocities(self) -> np.ndarray:
        """World-frame foot velocities, shape (2, 3): left, right."""
        return self.data.sensordata[self.idx.s_foot_vel].reshape(2, 3).copy()

    def foot_positions(self) -> np.ndarray:
        return self.data.sensordata[self.idx.s_foot_pos].reshape(2, 3).copy()

    def foot_contacts(self) -> np.ndarray:
        """True where a foot touches the ground (normal force > 0): left, right."""
        return self.data.sensordata[self.idx.s_touch] > 0.0
