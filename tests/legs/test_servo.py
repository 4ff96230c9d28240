"""The servo against the Kondo KRS-2572HV datasheet: speed, torque, 60-degree step time."""

import math

import mujoco
import numpy as np
import pytest

from legs.model import JOINTS, LegModel


def _free_leg(cfg) -> LegModel:
    """The leg in the air without gravity: the datasheet's no-load condition, nearly."""
    lm = LegModel(cfg)
    lm.model.opt.gravity[:] = 0
    lm.model.body_pos[mujoco.mj_name2id(lm.model, mujoco.mjtObj.mjOBJ_BODY, "base")][2] += 1.0
    return lm


def _step(lm: LegModel, joint: str, q0: float, q1: float, seconds: float) -> np.ndarray:
    lm.reset(np.full(4, q0))
    lm.data.ctrl[JOINTS.index(joint)] = q1
    out = []
    for _ in range(round(seconds / lm.model.opt.timestep)):
        mujoco.mj_step(lm.model, lm.data)
        out.append(lm.joint_angles()[JOINTS.index(joint)])
    return np.array(out)


def test_60_degree_step_takes_the_datasheet_time(legs_cfg):
    # The knee carries only the shin: the nearest the leg has to the datasheet's no-load test.
    lm = _free_leg(legs_cfg)
    q0 = -0.5
    q1 = q0 + math.radians(60)
    q = _step(lm, "knee_L", q0, q1, 0.4)
    arrived = np.flatnonzero(np.abs(q - q1) <= math.radians(1.0))[0] + 1
    t_s = arrived * lm.model.opt.timestep
    assert t_s == pytest.approx(legs_cfg.servo.no_load_speed_s_per_60deg, rel=0.10)


def test_speed_is_limited_to_no_load_speed(legs_cfg):
    lm = _free_leg(legs_cfg)
    q = _step(lm, "hip_L", -1.0, 1.5, 0.5)  # the full range: long enough to reach top speed
    speed = np.abs(np.diff(q)) / lm.model.opt.timestep
    omega0 = legs_cfg.servo.no_load_speed_rad_s
    assert speed.max() <= omega0 * 1.02
    assert speed.max() >= omega0 * 0.9  # and it does get there


def test_torque_never_exceeds_stall(legs_cfg):
    lm = LegModel(legs_cfg)
    lm.reset()
    stall = legs_cfg.servo.stall_torque_nm
    # Push the feet into the ground and thrash: the actuators must saturate, not exceed.
    rng = np.random.default_rng(1)
    peak = 0.0
    for i in range(1000):
        if i % 40 == 0:
            lm.data.ctrl[:] = np.where(rng.random(4) < 0.5, lm.joint_low, lm.joint_high)
        mujoco.mj_step(lm.model, lm.data)
        peak = max(peak, np.abs(lm.data.actuator_force).max())
    assert peak <= stall + 1e-9
    assert peak >= 0.99 * stall  # the limit was reached, so the check means something


def test_damping_is_stall_over_no_load_speed(legs_cfg):
    lm = LegModel(legs_cfg)
    s = legs_cfg.servo
    jid = mujoco.mj_name2id(lm.model, mujoco.mjtObj.mjOBJ_JOINT, "hip_L")
    assert lm.model.dof_damping[lm.model.jnt_dofadr[jid]] == pytest.approx(
        s.stall_torque_nm / ((math.pi / 3) / s.no_load_speed_s_per_60deg)
    )


def test_the_hips_hold_with_their_own_gain_where_it_is_set(legs_cfg):
    # servos set per joint (the ICS stretch is each servo's): a small load deflects each joint
    # by load / its gain, the hips by the hip gain and the knees by the common one
    cfg = legs_cfg.model_copy(
        update={
            "servo": legs_cfg.servo.model_copy(
                update={"kp_nm_per_rad": 10.0, "hip_kp_nm_per_rad": 20.0}
            )
        }
    )
    lm = _free_leg(cfg)
    lm.reset()
    load_nm = 0.05  # well under stall: the servos' linear range
    dofs = lm.idx.joint_qvel
    lm.data.qfrc_applied[dofs] = load_nm
    for _ in range(2000):
        mujoco.mj_step(lm.model, lm.data)
    deflection = np.abs(lm.joint_angles())
    expect = [load_nm / cfg.servo.kp_of(j) for j in JOINTS]
    assert deflection == pytest.approx(expect, rel=0.05)
    assert cfg.servo.kp_of("hip_L") == 20.0 and cfg.servo.kp_of("knee_R") == 10.0
