"""The legs hung from the quadrotor in MuJoCo: a free leg base that carries a replica of the
airframe, driven to JSBSim's state every physics step, and the force between them as the load.

Why not a mocap base: a mocap body has no velocity or acceleration in the dynamics, so legs hung
from one never feel the body accelerate.  Here the base is a real free body: the connector and hip
servos, with the airframe's mass and inertia rigidly on it.  Each step it starts from the state
JSBSim integrated and feels the forces JSBSim put on the airframe (rotors, drag; gravity is
MuJoCo's own), so within the step it accelerates as the airframe does and the legs feel it.  The
interaction force between the airframe replica and the rest (connector weight and inertia, hip
forces, what the ground pushes up through the legs) is what the legs put on the airframe; it goes
back to JSBSim at the attachment point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from legs.config import LegsConfig
from legs.model import LegModel, mjcf

# The airframe is drawn, not simulated, in MuJoCo (JSBSim flies it): sizes for the picture only,
# as fractions of the rotor arm (Phantom 3: a body about a third of the motor-to-motor span).
_BODY_HALF_FRACTION = (0.45, 0.3, 0.15)
_PROP_DISC_HALF_THICKNESS_M = 0.002
_ARM_RADIUS_FRACTION = 0.04


class CouplingConfig(BaseModel):
    """How the leg base hangs from the quadrotor (``configs/twin.yaml``, ``coupling``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    ride_height_m: Annotated[float, Field(gt=0.1, le=2.0)]  # hip above ground, held in flight


@dataclass(frozen=True)
class Airframe:
    """The quadrotor as the scene draws it, relative to the hip (leg base) frame, body FLU (m)."""

    cg_flu_m: tuple[float, float, float]
    rotors_flu_m: tuple[tuple[float, float, float], ...]
    prop_radius_m: float
    mass_kg: float  # as JSBSim carries it (without the legs)
    inertia_kgm2: tuple[float, float, float]  # principal, about the CG, body axes


def scene_spec(cfg: LegsConfig, coupling: CouplingConfig, airframe: Airframe) -> mujoco.MjSpec:
    """The legs' model with the paper's slide joint replaced by a free base that carries the
    airframe (mass, inertia and a drawing), a textured floor and a sky."""
    spec = mujoco.MjSpec.from_string(mjcf(cfg))
    spec.delete(spec.joint("base_x"))
    base = spec.body("base")
    base.add_freejoint(name="base_free")
    # The airframe's replica: its mass and inertia at its CG, rigidly on the base (a body with
    # no joint), so that MuJoCo solves each step's contact, servo and inertial loads with the
    # airframe's inertia in the loop, as the real bolted joint does.  The alternative, a base
    # held by a stiff weld to a frame that JSBSim moves, solves the weld for the legs alone; its
    # force, fed to JSBSim a step later, overshoots and diverges (the added-mass instability of
    # explicit co-simulation; we measured it).
    airframe_body = base.add_body(
        name="airframe",
        ipos=list(airframe.cg_flu_m),
        iquat=[1.0, 0.0, 0.0, 0.0],
        mass=airframe.mass_kg,
        inertia=list(airframe.inertia_kgm2),
        explicitinertial=True,
    )
    _draw_airframe(airframe_body, airframe)
    _dress_scene(spec)
    return spec


def _draw_airframe(base: mujoco.MjsBody, a: Airframe) -> None:
    arm = float(
        np.mean([np.hypot(x - a.cg_flu_m[0], y - a.cg_flu_m[1]) for x, y, _ in a.rotors_flu_m])
    )
    visual = {"contype": 0, "conaffinity": 0, "mass": 0.0, "group": 2}
    base.add_geom(
        name="airframe_body",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[f * arm for f in _BODY_HALF_FRACTION],
        pos=a.cg_flu_m,
        rgba=[0.95, 0.95, 0.97, 1.0],
        **visual,
    )
    for i, r in enumerate(a.rotors_flu_m):
        base.add_geom(
            name=f"arm_{i}",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[*a.cg_flu_m, *r],
            size=[_ARM_RADIUS_FRACTION * arm, 0, 0],
            rgba=[0.9, 0.9, 0.92, 1.0],
            **visual,
        )
        base.add_geom(
            name=f"prop_{i}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[a.prop_radius_m, _PROP_DISC_HALF_THICKNESS_M, 0],
            pos=r,
            rgba=[0.3, 0.3, 0.3, 0.35],
            **visual,
        )


def _dress_scene(spec: mujoco.MjSpec) -> None:
    tex = spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.45, 0.5, 0.55],
        rgb2=[0.6, 0.65, 0.7],
        width=256,
        height=256,
    )
    mat = spec.add_material(name="floor", texrepeat=[4, 4])
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    floor = spec.geom("floor")
    floor.material = "floor"
    floor.rgba = [1, 1, 1, 1]
    # a sky for the video (twin/video.py follows the base with its own camera)
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.4, 0.6, 0.8],
        rgb2=[0.0, 0.0, 0.0],
        width=512,
        height=3072,
    )


class CoupledLegs:
    """The legs' MuJoCo side of the twin.  World frame: x forward at the start, y left, z up,
    ground at z = 0 (DESIGN.md, Frames).  The base's origin is the hip point, which is the
    quadrotor's attachment point.

    Each physics step: :meth:`drive` the base to the airframe's state and forces, :meth:`step`,
    then :meth:`load_on_airframe` gives the force and moment that step put on the airframe.
    """

    def __init__(self, cfg: LegsConfig, coupling: CouplingConfig, airframe: Airframe):
        self.spec = scene_spec(cfg, coupling, airframe)
        self.model = self.spec.compile()
        self.legs = LegModel(cfg, self.model)
        self.data = self.legs.data
        m = self.model
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "base_free")
        self._bq, self._bv = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
        self._base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "base")
        self._airframe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "airframe")
        # what the airframe carries: the legs with the connector and hip servos
        self.mass_kg = float(m.body_mass.sum() - m.body_mass[self._airframe])
        self._xfrc = self.data.xfrc_applied[self._airframe]
        self._cfrc = self.data.cfrc_int[self._airframe]
        self._step = mujoco.mj_step
        self._qvel0 = np.zeros(m.nv)
        self._inv_dt = 1.0 / m.opt.timestep
        self._rne_post = mujoco.mj_rnePostConstraint

    def place(
        self,
        pos_m: np.ndarray,
        quat: tuple[float, float, float, float],
        joint_angles_rad: np.ndarray,
    ) -> None:
        """The base at the pose and at rest, the legs at ``joint_angles_rad`` with their servos
        holding it."""
        d, b = self.data, self._bq
        self.legs.reset(joint_angles_rad)
        d.qpos[b : b + 3] = pos_m
        d.qpos[b + 3 : b + 7] = quat
        mujoco.mj_forward(self.model, d)

    def drive(
        self,
        pos_m: np.ndarray,
        quat: tuple[float, float, float, float],
        vel_mps: np.ndarray,
        omega_flu_radps: np.ndarray,
        force_world_n: np.ndarray,
        torque_world_nm: np.ndarray,
    ) -> None:
        """Set the base to the airframe's state at the attachment point: position, attitude
        (body FLU to world), velocity (world), body rates (FLU: the free joint's local angular
        velocity), and the forces on the airframe other than gravity and the legs (world, at
        and about its CG), which JSBSim applied in its last step."""
        d, b, v = self.data, self._bq, self._bv
        d.qpos[b : b + 3] = pos_m
        d.qpos[b + 3 : b + 7] = quat
        d.qvel[v : v + 3] = vel_mps
        d.qvel[v + 3 : v + 6] = omega_flu_radps
        self._xfrc[:3] = force_world_n
        self._xfrc[3:] = torque_world_nm

    def step(self) -> None:
        d = self.data
        self._qvel0[:] = d.qvel
        self._step(self.model, d)
        # MuJoCo's implicit integrators leave the explicit acceleration in qacc, which differs
        # from the one they integrated by up to 150 m/s^2 here (the servos' damping is taken
        # implicitly); the load is the one that goes with the motion MuJoCo integrated
        np.subtract(d.qvel, self._qvel0, out=d.qacc)
        d.qacc *= self._inv_dt

    def load_on_airframe(self) -> tuple[np.ndarray, np.ndarray]:
        """Force (world, N) and moment about the hip (world, N m) that the rest of the robot put
        on the airframe in the last step.

        ``cfrc_int`` of the airframe body is the force its parent (the base) exerts on it, as
        MuJoCo solved the step: a spatial force (torque, force) in world axes about the tree's
        centre of mass, moved here to the hip.  Kinematics are those of the state the step
        started from, the accelerations those it integrated (:meth:`step`)."""
        d = self.data
        self._rne_post(self.model, d)
        tx, ty, tz, fx, fy, fz = self._cfrc
        cx, cy, cz = d.subtree_com[self._base]
        hx, hy, hz = d.xpos[self._base]
        rx, ry, rz = cx - hx, cy - hy, cz - hz  # from the hip to the tree's COM
        # plain floats: np.cross on 3-vectors costs 40 us, a tenth of the whole physics step
        return (
            np.array((fx, fy, fz)),
            np.array((tx + ry * fz - rz * fy, ty + rz * fx - rx * fz, tz + rx * fy - ry * fx)),
        )

    # --- readings ----------------------------------------------------------------------------
    def composite_inertia(self, *, rigid_only: bool = False) -> tuple[float, np.ndarray]:
        """Mass (kg) and the diagonal of the inertia (kg m^2, base axes) about their centre of
        mass of the whole robot, airframe and legs in their present pose, or with ``rigid_only``
        of the parts bolted together (airframe, connector and hip servos) without the legs."""
        m, d = self.model, self.data
        bodies = [b for b in range(1, m.nbody) if m.body_rootid[b] == self._base]
        if rigid_only:
            bodies = [self._base, self._airframe]
        mass = m.body_mass[bodies]
        com = (mass[:, None] * d.xipos[bodies]).sum(0) / mass.sum()
        inertia = np.zeros((3, 3))
        for b in bodies:
            rot = d.ximat[b].reshape(3, 3)
            r = d.xipos[b] - com
            inertia += rot @ np.diag(m.body_inertia[b]) @ rot.T
            inertia += m.body_mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
        base_rot = d.xmat[self._base].reshape(3, 3)
        return float(mass.sum()), np.diag(base_rot.T @ inertia @ base_rot).copy()

    def base_position(self) -> np.ndarray:
        return self.data.qpos[self._bq : self._bq + 3].copy()

    def base_velocity(self) -> np.ndarray:
        return self.data.qvel[self._bv : self._bv + 3].copy()
