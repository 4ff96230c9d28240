"""The whole robot as one MuJoCo multibody: a free base (the connector and hip servos) that
carries the airframe rigidly (its mass and inertia at its CG), the two legs, the floor.

MuJoCo integrates all of it, implicitly, contacts included: one integrator for every rigid body
(DESIGN.md, Plant).  JSBSim's forces on the airframe (rotors, drag) come in through six motors
on a site at the airframe's CG, a wrench in body axes (FLU), so that no rotation is done in
Python.  Sensors on the same site give the pose, velocity, body rates, an IMU's specific force
and the acceleration; a site at the attachment point gives the force and moment the rest of the
robot puts on the airframe (the tether load).  Everything is computed in MuJoCo's C loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from aero.quadrotor import G0_MPS2
from legs.config import LegsConfig
from legs.model import mjcf

# The airframe's shell has no collision geometry: sizes for the picture only, as fractions of
# the rotor arm (Phantom 3: a body about a third of the motor-to-motor span).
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
    mass_kg: float  # as JSBSim's mass model carries it (without the legs)
    inertia_kgm2: tuple[float, float, float]  # principal, about the CG, body axes


# the six motors that carry JSBSim's wrench on the airframe (body FLU, at its CG), in this order
WRENCH = ("airframe_fx", "airframe_fy", "airframe_fz", "airframe_mx", "airframe_my", "airframe_mz")
CG_SITE = "airframe_cg"
HIP_SITE = "hip"
# The ground rig: a biped on two point feet cannot stand with its rotors off (the plant's robot,
# disarmed, falls over in about a second), so a lab holds it on a stand or a safety line.  A
# weld from the airframe to a mocap body, active while the vehicle is disarmed
# (``Plant.hold``), holds the airframe where it is; armed, it lets go.
RIG_BODY = "rig"
RIG_WELD = "rig_weld"


def scene_spec(cfg: LegsConfig, coupling: CouplingConfig, airframe: Airframe) -> mujoco.MjSpec:
    """The legs' model with the paper's slide joint replaced by a free base that carries the
    airframe (mass, inertia, the motors of its wrench, its sensors and a drawing), a textured
    floor and a sky."""
    spec = mujoco.MjSpec.from_string(mjcf(cfg))
    # standard gravity, as JSBSim's figures and the autopilot's weight take it (MuJoCo's
    # default is 9.81)
    spec.option.gravity = [0.0, 0.0, -G0_MPS2]
    spec.delete(spec.joint("base_x"))
    base = spec.body("base")
    base.add_freejoint(name="base_free")
    # The airframe: its mass and inertia at its CG, rigidly on the base (a body with no
    # joint, as the real bolted joint), so that MuJoCo solves each step's contact, servo and
    # inertial loads with the airframe's inertia in the loop.
    airframe_body = base.add_body(
        name="airframe",
        ipos=list(airframe.cg_flu_m),
        iquat=[1.0, 0.0, 0.0, 0.0],
        mass=airframe.mass_kg,
        inertia=list(airframe.inertia_kgm2),
        explicitinertial=True,
    )
    airframe_body.add_site(name=CG_SITE, pos=list(airframe.cg_flu_m), group=4)
    airframe_body.add_site(name=HIP_SITE, pos=[0.0, 0.0, 0.0], group=4)
    for k, name in enumerate(WRENCH):
        gear = [0.0] * 6
        gear[k] = 1.0
        spec.add_actuator(name=name, target=CG_SITE, trntype=mujoco.mjtTrn.mjTRN_SITE, gear=gear)
    sensors = (
        ("cg_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS, CG_SITE),  # world
        ("cg_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, CG_SITE),  # body FLU -> world
        ("cg_vel", mujoco.mjtSensor.mjSENS_FRAMELINVEL, CG_SITE),  # world
        ("cg_vel_body", mujoco.mjtSensor.mjSENS_VELOCIMETER, CG_SITE),  # FLU
        ("gyro", mujoco.mjtSensor.mjSENS_GYRO, CG_SITE),  # FLU
        ("accelerometer", mujoco.mjtSensor.mjSENS_ACCELEROMETER, CG_SITE),  # FLU
        ("cg_acc", mujoco.mjtSensor.mjSENS_FRAMELINACC, CG_SITE),  # world
        ("hip_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS, HIP_SITE),  # world
        ("hip_vel", mujoco.mjtSensor.mjSENS_FRAMELINVEL, HIP_SITE),  # world
        ("tether_force", mujoco.mjtSensor.mjSENS_FORCE, HIP_SITE),  # FLU
        ("tether_torque", mujoco.mjtSensor.mjSENS_TORQUE, HIP_SITE),  # FLU, about the hip
    )
    for name, kind, site in sensors:
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    rig = spec.worldbody.add_body(name=RIG_BODY, mocap=True)
    weld = spec.add_equality(name=RIG_WELD, type=mujoco.mjtEq.mjEQ_WELD)
    weld.objtype = mujoco.mjtObj.mjOBJ_BODY
    weld.name1, weld.name2 = "airframe", rig.name
    weld.active = False
    # the airframe's frame on the rig's: anchor at the origin, relative pose the identity, the
    # torque held as the force (MuJoCo's weld data: anchor 3, relpose 7, torquescale 1, and a
    # spare)
    weld.data = [0.0] * 3 + [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0] + [1.0, 0.0]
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
    # a sky for the video (twin/flights/video.py follows the base with its own camera)
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.4, 0.6, 0.8],
        rgb2=[0.0, 0.0, 0.0],
        width=512,
        height=3072,
    )
