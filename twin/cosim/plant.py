"""The plant: the robot's physics, JSBSim and MuJoCo in lockstep, stepped on four motor commands
(normalised ESC duty) and four servo targets.

MuJoCo integrates the whole multibody (airframe, connector, legs, contacts) implicitly; JSBSim
is the airframe's force model (motors, rotors, battery, drag, wind) evaluated at MuJoCo's state
every tick (``Quadrotor(host_propagation=True)``).  A tick is ``substeps`` MuJoCo steps (1:
the engines in lockstep; more: the force model and whoever drives the plant run at the lower
rate, their outputs held over the tick, as PX4's SITL holds its lockstep physics' inputs).  One
tick from time t:

1. the airframe's state at t from the free base's qpos and qvel (a compiled kernel); what an
   autopilot reads (:meth:`Plant.readings`) comes from here;
2. JSBSim's force models at that state with the motor commands: rotor speeds and the battery
   advance a tick, the airframe's wrench comes out;
3. the wrench and the servo targets go in and MuJoCo steps ``substeps`` times (``mj_step``:
   every sensor at t, the pose, the IMU, contact forces and the tether load, then the tick's
   other physics steps in one call, their sensors off: nobody reads them).

:meth:`Plant.step` returns the :class:`PlantState` of instant t, every field of the same
instant.  Frames: the state is in MuJoCo's world (x forward at the start, y left, z up, ground
at z = 0) and body FLU; the readings for an autopilot are NED / FRD, converted in
``aero.frames`` (DESIGN.md, Frames).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from aero.config import AeroConfig
from aero.frames import (
    compiled_readings_from_sensors,
    frd_to_flu,
    quat_yaw,
    rotate_many,
    yaw_many,
)
from aero.quadrotor import G0_MPS2, Quadrotor
from aero.readings import BATTERY_A, BATTERY_V, N_READINGS
from legs.config import LegsConfig
from legs.model import JOINTS, LegModel
from twin.cosim.scene import (
    CG_SITE,
    RIG_BODY,
    RIG_WELD,
    WRENCH,
    Airframe,
    CouplingConfig,
    scene_spec,
)
from twin.jit import compiled

N_SERVOS = len(JOINTS)
NO_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)  # MuJoCo's flag: sensors off


def _sensor(model: mujoco.MjModel, name: str) -> slice:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if sid < 0:
        raise KeyError(name)
    adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
    return slice(adr, adr + dim)


@dataclass(frozen=True)
class _Index:
    """Addresses into sensordata and ctrl, resolved once by name."""

    cg_pos: slice
    cg_quat: slice
    cg_vel: slice
    cg_vel_body: slice
    gyro: slice
    accelerometer: slice
    cg_acc: slice
    hip_pos: slice
    hip_vel: slice
    tether_force: slice
    tether_torque: slice
    joint_pos: slice
    joint_vel: slice
    foot_pos: slice
    foot_vel: slice
    touch: slice
    wrench: slice  # into ctrl
    servos: slice  # into ctrl


def cg_kinematics(
    qpos: np.ndarray, qvel: np.ndarray, bq: int, bv: int, c: np.ndarray, out: np.ndarray
) -> None:
    """The state of a point ``c`` (body FLU) of a free body from its joint's qpos (position,
    quaternion body to world) and qvel (linear velocity of the body's origin, world; angular
    velocity, body axes: MuJoCo's free joint) into ``out``: position (3), quaternion (4),
    velocity (3, world), velocity (3, body), angular velocity (3, body)."""
    px, py, pz = qpos[bq], qpos[bq + 1], qpos[bq + 2]
    w, x, y, z = qpos[bq + 3], qpos[bq + 4], qpos[bq + 5], qpos[bq + 6]
    vx, vy, vz = qvel[bv], qvel[bv + 1], qvel[bv + 2]
    wx, wy, wz = qvel[bv + 3], qvel[bv + 4], qvel[bv + 5]
    cx, cy, cz = c[0], c[1], c[2]
    # R, body to world (aero.frames.quat_to_rotmat)
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    out[0] = px + r00 * cx + r01 * cy + r02 * cz
    out[1] = py + r10 * cx + r11 * cy + r12 * cz
    out[2] = pz + r20 * cx + r21 * cy + r22 * cz
    out[3], out[4], out[5], out[6] = w, x, y, z
    # the origin's velocity in body axes, plus omega x c
    bx = r00 * vx + r10 * vy + r20 * vz + wy * cz - wz * cy
    by = r01 * vx + r11 * vy + r21 * vz + wz * cx - wx * cz
    bz = r02 * vx + r12 * vy + r22 * vz + wx * cy - wy * cx
    out[7] = r00 * bx + r01 * by + r02 * bz
    out[8] = r10 * bx + r11 * by + r12 * bz
    out[9] = r20 * bx + r21 * by + r22 * bz
    out[10], out[11], out[12] = bx, by, bz
    out[13], out[14], out[15] = wx, wy, wz


def tick_imu(tick0: np.ndarray, cg_now: np.ndarray, g: np.ndarray, dt_s: float, out: np.ndarray):
    """An integrated IMU's reading of a tick into ``out``: the attitude at its start
    (``tick0[0:4]``), then the specific force over it from the CG's change of velocity
    (``tick0[4:7]`` at the start, ``cg_now[7:10]`` at the end, world), rotated into the body
    (FLU) by that attitude; ``g``: gravity, world."""
    w, x, y, z = tick0[0], tick0[1], tick0[2], tick0[3]
    fx = (cg_now[7] - tick0[4]) / dt_s - g[0]
    fy = (cg_now[8] - tick0[5]) / dt_s - g[1]
    fz = (cg_now[9] - tick0[6]) / dt_s - g[2]
    out[0], out[1], out[2], out[3] = w, x, y, z
    # R^T f, R body to world (aero.frames.quat_to_rotmat)
    out[4] = (1 - 2 * (y * y + z * z)) * fx + 2 * (x * y + w * z) * fy + 2 * (x * z - w * y) * fz
    out[5] = 2 * (x * y - w * z) * fx + (1 - 2 * (x * x + z * z)) * fy + 2 * (y * z + w * x) * fz
    out[6] = 2 * (x * z + w * y) * fx + 2 * (y * z - w * x) * fy + (1 - 2 * (x * x + y * y)) * fz


class PlantState:
    """The robot at one instant, as :meth:`Plant.step` left it: world frame (z up) and body FLU,
    SI units.  Fields are views into the plant's buffers, valid until the plant's next
    :meth:`Plant.readings` or :meth:`Plant.step`; :meth:`copy` keeps one.

    Pose, velocity and joints are those the step started from; accelerations, the IMU, foot
    forces and the tether load are what MuJoCo solved for that instant with the wrench JSBSim
    gave for it; rotor speeds and battery are JSBSim's at that instant (before its step).
    """

    __slots__ = ("time_us", "_s", "_jsb", "_wrench", "_i", "_hip_from_cg_flu", "_gravity")

    def __init__(self, time_us, sensordata, jsbsim, wrench, index, hip_from_cg_flu, gravity):
        self.time_us: int = time_us
        self._s: np.ndarray = sensordata
        self._jsb: np.ndarray = jsbsim  # rpm x4, battery V, A, SoC
        self._wrench: np.ndarray = wrench  # JSBSim's, FLU at the CG: force, moment
        self._i: _Index = index
        self._hip_from_cg_flu: np.ndarray = hip_from_cg_flu
        self._gravity: np.ndarray = gravity  # world, m/s^2

    def copy(self) -> PlantState:
        return PlantState(
            self.time_us,
            self._s.copy(),
            self._jsb.copy(),
            self._wrench.copy(),
            self._i,
            self._hip_from_cg_flu,
            self._gravity,
        )

    @property
    def time_s(self) -> float:
        return self.time_us * 1e-6

    @property
    def raw_sensors(self) -> np.ndarray:
        """MuJoCo's sensordata of the instant, for recorders (:meth:`Plant.states_from`)."""
        return self._s

    @property
    def raw_jsbsim(self) -> np.ndarray:
        """JSBSim's readings of the instant: rotor rpm x4, battery V, A, state of charge."""
        return self._jsb

    # the airframe (its CG)
    @property
    def position_m(self) -> np.ndarray:
        """The airframe's CG, world (what motion capture tracks)."""
        return self._s[self._i.cg_pos]

    @property
    def quat(self) -> np.ndarray:
        """Attitude (w, x, y, z), body FLU to world."""
        return self._s[self._i.cg_quat]

    @property
    def velocity_mps(self) -> np.ndarray:
        """The CG's velocity, world."""
        return self._s[self._i.cg_vel]

    @property
    def velocity_body_flu_mps(self) -> np.ndarray:
        """The CG's velocity in body axes (FLU)."""
        return self._s[self._i.cg_vel_body]

    @property
    def acceleration_mps2(self) -> np.ndarray:
        """The CG's acceleration, world (MuJoCo's frame acceleration carries gravity's offset:
        it is taken out)."""
        return self._s[self._i.cg_acc] + self._gravity

    @property
    def rates_flu_radps(self) -> np.ndarray:
        """Body rates, FLU: what a gyro reads."""
        return self._s[self._i.gyro]

    @property
    def specific_force_flu_mps2(self) -> np.ndarray:
        """What an accelerometer at the CG reads (body FLU; +g up when at rest)."""
        return self._s[self._i.accelerometer]

    @property
    def yaw_rad(self) -> float:
        """Heading, counter-clockwise from the world's x."""
        w, x, y, z = self._s[self._i.cg_quat]
        return quat_yaw(w, x, y, z)

    # the attachment point (the legs' base, the hip)
    @property
    def hip_position_m(self) -> np.ndarray:
        return self._s[self._i.hip_pos]

    @property
    def hip_velocity_mps(self) -> np.ndarray:
        return self._s[self._i.hip_vel]

    @property
    def tether_force_flu_n(self) -> np.ndarray:
        """Force the rest of the robot (connector, legs, the ground through them) puts on the
        airframe, body FLU.  MuJoCo's force sensor gives the airframe's interaction with its
        parent including the motors' wrench (actuator forces are not external forces in
        ``mj_rnePostConstraint``); the wrench is taken out."""
        return self._s[self._i.tether_force] - self._wrench[:3]

    @property
    def tether_torque_flu_nm(self) -> np.ndarray:
        """Moment of that load about the hip, body FLU."""
        r = self._hip_from_cg_flu
        f = self._wrench[:3]
        m_hip = self._wrench[3:] - np.cross(r, f)  # the wrench's moment about the hip
        return self._s[self._i.tether_torque] - m_hip

    @property
    def airframe_wrench_flu(self) -> np.ndarray:
        """JSBSim's force (N) and moment about the CG (N m) on the airframe, FLU: rotors and
        drag, gravity apart."""
        return self._wrench

    # the legs
    @property
    def joint_angles_rad(self) -> np.ndarray:
        return self._s[self._i.joint_pos]

    @property
    def joint_velocities_radps(self) -> np.ndarray:
        return self._s[self._i.joint_vel]

    @property
    def foot_positions_m(self) -> np.ndarray:
        """(2, 3) world: left, right."""
        return self._s[self._i.foot_pos].reshape(2, 3)

    @property
    def foot_velocities_mps(self) -> np.ndarray:
        return self._s[self._i.foot_vel].reshape(2, 3)

    @property
    def foot_forces_n(self) -> np.ndarray:
        """Normal force of the ground on each foot (touch sensors): left, right."""
        return self._s[self._i.touch]

    @property
    def foot_contacts(self) -> np.ndarray:
        return self._s[self._i.touch] > 0.0

    # JSBSim's
    @property
    def rotor_rpm(self) -> np.ndarray:
        return self._jsb[0:4]

    @property
    def battery_voltage_v(self) -> float:
        return float(self._jsb[4])

    @property
    def battery_current_a(self) -> float:
        return float(self._jsb[5])

    @property
    def battery_soc(self) -> float:
        return float(self._jsb[6])


class Plant:
    """The robot's physics.  Call :meth:`readings` (what an autopilot reads now) and then
    :meth:`step` with four motor commands and four servo targets, once per physics step.

    ``aero`` configures JSBSim's vehicle; its start height and attitude are not used (the robot
    starts standing, :meth:`reset`), nor its point-mass payload (the legs are in MuJoCo).
    """

    def __init__(
        self,
        aero: AeroConfig,
        legs: LegsConfig,
        coupling: CouplingConfig,
        *,
        seed: int = 0,
        substeps: int = 1,
    ):
        """``substeps``: MuJoCo's physics steps (``aero``'s physics rate) per tick, the force
        model's and the driver's step."""
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, not {substeps}")
        # the rotors start still (a standing start); JSBSim's own state is held (host_propagation)
        start = aero.start.model_copy(update={"spin_up_s": 0.0})
        self.physics_dt_us = aero.dt_us  # MuJoCo's step
        self.physics_dt_s = self.physics_dt_us * 1e-6
        self.substeps = substeps
        self.aero_config = aero.model_copy(
            update={
                "seed": seed,
                "payload": aero.payload.model_copy(update={"point_mass": False}),
                "start": start,
                # JSBSim steps once a tick
                "physics_rate_hz": aero.physics_rate_hz // substeps,
            }
        )
        if aero.physics_rate_hz % substeps or 1_000_000 % self.aero_config.physics_rate_hz:
            raise ValueError(
                f"{substeps} substeps of {aero.physics_rate_hz} Hz physics are not a whole "
                "number of microseconds"
            )
        self.coupling = coupling
        quad = Quadrotor(self.aero_config, host_propagation=True)
        self.quad = quad
        self.dt_us = self.aero_config.dt_us  # the tick
        self.dt_s = self.dt_us * 1e-6
        attach = np.array(quad.attachment_from_cg_frd_m)
        cg_flu = frd_to_flu(-attach)  # the CG seen from the hip
        rotors = tuple(
            tuple(float(v) for v in frd_to_flu(np.array(r) - attach))
            for r in quad.rotor_hubs_frd_m()
        )
        airframe = Airframe(
            tuple(float(v) for v in cg_flu),
            rotors,
            quad.params.prop_diameter_m / 2,
            quad.params.mass_kg,
            quad.params.inertia_kgm2,
        )
        self.airframe = airframe
        self.spec = scene_spec(legs, coupling, airframe)
        self.model = self.spec.compile()
        self.legs = LegModel(legs, self.model)
        self.data = self.legs.data
        m = self.model
        if abs(m.opt.timestep - self.physics_dt_s) > 1e-12:
            raise ValueError(
                f"MuJoCo's step {m.opt.timestep} s is not the physics step {self.physics_dt_s} s"
            )
        self.lever_m = float(cg_flu[2])  # the CG stands this high above the hip, level
        # what the vehicle's config says of the start, as the plant starts (reset)
        self.aero_config = self.aero_config.model_copy(
            update={
                "start": start.model_copy(
                    update={
                        "height_m": coupling.ride_height_m + self.lever_m,
                        "roll_deg": 0.0,
                        "pitch_deg": 0.0,
                        "yaw_deg": 0.0,
                    }
                )
            }
        )
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "base_free")
        self._bq, self._bv = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
        self._airframe = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "airframe")
        self._rig_mocap = int(
            m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)]
        )
        self._rig_weld = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, RIG_WELD)
        w0 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, WRENCH[0])
        s0 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, JOINTS[0])
        leg_idx = self.legs.idx
        self.idx = _Index(
            cg_pos=_sensor(m, "cg_pos"),
            cg_quat=_sensor(m, "cg_quat"),
            cg_vel=_sensor(m, "cg_vel"),
            cg_vel_body=_sensor(m, "cg_vel_body"),
            gyro=_sensor(m, "gyro"),
            accelerometer=_sensor(m, "accelerometer"),
            cg_acc=_sensor(m, "cg_acc"),
            hip_pos=_sensor(m, "hip_pos"),
            hip_vel=_sensor(m, "hip_vel"),
            tether_force=_sensor(m, "tether_force"),
            tether_torque=_sensor(m, "tether_torque"),
            joint_pos=leg_idx.s_joint_pos,
            joint_vel=leg_idx.s_joint_vel,
            foot_pos=leg_idx.s_foot_pos,
            foot_vel=leg_idx.s_foot_vel,
            touch=leg_idx.s_touch,
            wrench=slice(w0, w0 + len(WRENCH)),
            servos=slice(s0, s0 + N_SERVOS),
        )
        if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, CG_SITE) < 0:
            raise ValueError("the scene has no CG site")
        self.mass_kg = float(m.body_mass.sum())  # the whole robot
        self.airframe_mass_kg = airframe.mass_kg
        self._readings = np.zeros(N_READINGS)
        self._jsb = np.zeros(7)
        self._fill_readings = compiled_readings_from_sensors()
        # the IMU's reading of the last tick, as twin.onboard.imu.ImuBlock lays it out: the
        # attitude at the tick's start, then (FORCE_AT on) the specific force averaged over
        # the tick, from the CG's change of velocity (an autopilot's integrated IMU: PX4's
        # delta velocity over its sample, integrated from the sensor's kHz readings; a
        # reading of the instant would alias the foot strikes at a tick of several ms)
        self.imu_row = np.zeros(7)
        self.imu_row_force_at = 4
        self._tick0 = np.zeros(7)  # the last tick's start: quaternion, CG velocity (world)
        self._g = np.array(m.opt.gravity)
        # the CG now: position, quaternion, velocity (world), velocity and rates (body FLU)
        self._cg_now = np.zeros(16)
        self._cg_flu = np.asarray(cg_flu, dtype=float)
        self._cg_kinematics = compiled(cg_kinematics)  # every tick
        self._imu_kernel = compiled(tick_imu)
        self._mj_step = mujoco.mj_step
        self._rest = substeps - 1
        self._hip_from_cg_flu = -np.asarray(cg_flu)
        self.batched = False
        self._own_state()
        self.reset()

    # --- set-up ------------------------------------------------------------------------------
    def reset(self, joint_angles_rad: np.ndarray | None = None) -> None:
        """A standing start: the hip at the ride height and level, heading along x, the legs
        in the zero posture (or ``joint_angles_rad``) with the feet on the ground and their
        servos holding it, the rotors still."""
        pose = np.zeros(N_SERVOS) if joint_angles_rad is None else np.asarray(joint_angles_rad)
        if self.batched:
            self.batched = False
            self._own_state()
        self.quad.reset()
        d, b = self.data, self._bq
        self.legs.reset(pose)
        d.qpos[b : b + 3] = (0.0, 0.0, self.coupling.ride_height_m)
        d.qpos[b + 3 : b + 7] = (1.0, 0.0, 0.0, 0.0)
        d.ctrl[self.idx.wrench] = 0.0
        d.eq_active[self._rig_weld] = 0
        mujoco.mj_forward(self.model, d)
        self.time_us = 0
        self._fresh = False
        self._jsb_next = self.quad.host_readings()

    def hold(self, on: bool) -> None:
        """The ground rig (``twin.cosim.scene``): ``on`` holds the airframe where it is now, as
        a lab's stand holds a disarmed robot; off lets it go."""
        d = self.data
        if on and not d.eq_active[self._rig_weld]:
            d.mocap_pos[self._rig_mocap] = d.xpos[self._airframe]
            d.mocap_quat[self._rig_mocap] = d.xquat[self._airframe]
        d.eq_active[self._rig_weld] = 1 if on else 0

    @property
    def held(self) -> bool:
        return bool(self.data.eq_active[self._rig_weld])

    # --- the loop ----------------------------------------------------------------------------
    def _now(self) -> None:
        """The CG's state now, from the free base's qpos and qvel (MuJoCo's sensors of this
        instant are only computed by the step that starts from it), and JSBSim's readings."""
        if not self._fresh:
            self._cg_kinematics(
                self._qpos, self._qvel, self._bq, self._bv, self._cg_flu, self._cg_now
            )
            self._jsb[:] = self._jsb_next
            self._fresh = True

    def readings(self) -> np.ndarray:
        """What a flight controller reads now, as ``aero.Quadrotor.fast_readings`` lays it out
        (NED position of the CG above the world origin on the ground, NED velocity, roll,
        pitch, yaw, FRD body rates, battery voltage and current).  A view: valid until the
        next step."""
        self._now()
        r = self._readings
        self._fill_readings(r, self._cg_now, 0, 7, 3, 13)
        jsb = self._jsb
        r[BATTERY_V], r[BATTERY_A] = jsb[4], jsb[5]
        return r

    def imu_reading(self) -> np.ndarray:
        """The last tick's IMU reading (``imu_row``: attitude at its start, body FLU to world,
        and the mean specific force over it, body FLU; +g up at rest).  A view, valid until
        the next call."""
        self._now()
        self._imu_kernel(self._tick0, self._cg_now, self._g, self.dt_s, self.imu_row)
        return self.imu_row

    def imu_readings_from(self, vel_world_mps: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """:meth:`imu_reading` of recorded ticks (the CG's velocity, world, and attitude at
        each): row k the reading over tick k, the last tick's its own instant's accelerometer
        unknown (repeated from the one before)."""
        n = len(vel_world_mps)
        out = np.zeros((n, 3))
        if n < 2:
            return out
        f = np.diff(vel_world_mps, axis=0) / self.dt_s - self._g  # world, per tick
        q = quat[:-1]
        w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
        out[:-1, 0] = (
            (1 - 2 * (y * y + z * z)) * fx + 2 * (x * y + w * z) * fy + 2 * (x * z - w * y) * fz
        )
        out[:-1, 1] = (
            2 * (x * y - w * z) * fx + (1 - 2 * (x * x + z * z)) * fy + 2 * (y * z + w * x) * fz
        )
        out[:-1, 2] = (
            2 * (x * z + w * y) * fx + 2 * (y * z - w * x) * fy + (1 - 2 * (x * x + y * y)) * fz
        )
        out[-1] = out[-2]
        return out

    def cg_pose_now(self) -> tuple[np.ndarray, float]:
        """The airframe CG's position (world, a view valid until the next step) and heading
        (counter-clockwise from x) now: what motion capture sees."""
        self._now()
        c = self._cg_now
        return c[0:3], quat_yaw(c[3], c[4], c[5], c[6])

    def step(self, motors, servos) -> PlantState:
        """One tick with four ESC duties in [0, 1] (rotors 0..3 as in
        ``aero.Quadrotor.set_esc``) and four servo targets (rad, ``legs.model.JOINTS``), held
        over its physics steps.  Returns the state at the tick's start."""
        self.force_model(motors, servos)
        self.physics()
        return self.stepped()

    def physics(self) -> None:
        """The tick's MuJoCo steps (:meth:`step`, between :meth:`force_model` and
        :meth:`stepped`): the first computes every sensor at its start (the state returned: the
        tick's instant), the rest of the tick in one call without them."""
        m, d = self.model, self.data
        self._mj_step(m, d)
        if self._rest:
            opt = m.opt
            flags = opt.disableflags
            opt.disableflags = flags | NO_SENSORS
            self._mj_step(m, d, self._rest)
            opt.disableflags = flags

    def force_model(self, motors, servos) -> None:
        """The tick's first part (:meth:`step`): JSBSim's force model at the state now with
        the motor commands, its wrench and the servo targets into MuJoCo's controls.  Then
        :meth:`physics` (or a batch's, ``twin.robot_batch``, for many plants at once) and
        :meth:`stepped`."""
        self._now()
        quad = self.quad
        quad.set_esc(motors)
        self._tick0[:] = self._cg_now[3:10]
        _, _, z, qw, qx, qy, qz, _, _, _, u, v, w, _, _, _ = self._cg_now.tolist()
        # the edge: FLU and world to FRD and NED, as aero.frames.velocity_flu_to_frd and
        # quat_world_to_ned, written out (this runs every physics step)
        quad.step_at((u, -v, -w), (qw, qx, -qy, -qz), z)
        # and back: JSBSim's FRD wrench to FLU (aero.frames.wrench_frd_to_flu), a value at a time
        fx, fy, fz, mx, my, mz = quad.loads_frd()
        wr = self._wrench
        wr[0], wr[1], wr[2], wr[3], wr[4], wr[5] = fx, -fy, -fz, mx, -my, -mz
        self._servos[:] = servos

    def stepped(self) -> PlantState:
        """The tick's last part, its physics stepped: the state of the tick's instant."""
        self._fresh = False
        # JSBSim's readings for the next instant (its step has ended there); the state
        # returned keeps this instant's until the next step
        self._jsb_next = self.quad.host_readings()
        state = self._state
        state.time_us = self.time_us
        self.time_us += self.dt_us
        return state

    # --- in a batch ---------------------------------------------------------------------------
    def _own_state(self) -> None:
        """The plant's MuJoCo state in its own MjData (its views: JSBSim's wrench goes straight
        into the motors' controls, where the state reads it)."""
        d = self.data
        self._bind(d.qpos, d.qvel, d.ctrl)

    def _bind(self, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        self._qpos, self._qvel = qpos, qvel
        self._wrench = ctrl[self.idx.wrench]
        self._servos = ctrl[self.idx.servos]
        self._state = PlantState(
            0,
            self.data.sensordata,
            self._jsb,
            self._wrench,
            self.idx,
            self._hip_from_cg_flu,
            self._g,
        )
        self._fresh = False

    def attach(self, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray) -> None:
        """Hand the MuJoCo state to a batch's row (``twin.robot_batch``: its live views of
        this simulation's qpos, qvel and ctrl, the row loaded with this plant's state by the
        caller): from now on the plant reads and writes them, and the batch steps the physics
        between :meth:`force_model` and :meth:`stepped` (its sensors copied into this plant's
        ``data.sensordata``).  :meth:`reset` takes the state back."""
        self.batched = True
        self._bind(qpos, qvel, ctrl)

    # --- readings ----------------------------------------------------------------------------
    def bolted_inertia_kgm2(self) -> tuple[float, float, float]:
        """The diagonal of the inertia (kg m^2, body axes, about their common CG) of the parts
        bolted together: airframe, connector and hip servos, without the legs."""
        base = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "base")
        return self._inertia_of([base, self._airframe])

    def composite_inertia_kgm2(self) -> tuple[float, float, float]:
        """The same of the whole robot in its present pose, legs included."""
        return self._inertia_of(list(range(1, self.model.nbody)))

    def hanging_moment_frd_nm(self) -> tuple[float, float, float]:
        """The moment (N m, body FRD, about the airframe's CG) that the weight of everything
        hung from the airframe (connector, hip servos, legs in their present pose) puts on it
        with the body level: the steady moment an autopilot must hold in flight (the legs'
        weight is behind the hip in the zero posture)."""
        m, d = self.model, self.data
        c = d.xipos[self._airframe]
        g = m.opt.gravity
        total = np.zeros(3)
        for b in range(1, m.nbody):
            if b != self._airframe:
                total += np.cross(d.xipos[b] - c, m.body_mass[b] * g)
        x, y, z = d.xmat[self._airframe].reshape(3, 3).T @ total  # world to body FLU
        return float(x), float(-y), float(-z)  # FLU to FRD (aero.frames.flu_to_frd)

    def _inertia_of(self, bodies: list[int]) -> tuple[float, float, float]:
        m, d = self.model, self.data
        mass = m.body_mass[bodies]
        com = (mass[:, None] * d.xipos[bodies]).sum(0) / mass.sum()
        inertia = np.zeros((3, 3))
        for b in bodies:
            rot = d.ximat[b].reshape(3, 3)
            r = d.xipos[b] - com
            inertia += rot @ np.diag(m.body_inertia[b]) @ rot.T
            inertia += m.body_mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
        base_rot = d.xmat[self._airframe].reshape(3, 3)
        diag = np.diag(base_rot.T @ inertia @ base_rot)
        return float(diag[0]), float(diag[1]), float(diag[2])

    def weight_n(self) -> float:
        return self.mass_kg * G0_MPS2

    def step_probe(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The buffers a :class:`PlantState` reads (sensordata, wrench, JSBSim's readings), to
        size a recorder's arrays."""
        return self.data.sensordata, self._wrench, self._jsb

    def states_from(
        self, sensors: np.ndarray, wrench: np.ndarray, jsbsim: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Recorded rows of :attr:`PlantState.raw_sensors`, ``airframe_wrench_flu`` and
        ``raw_jsbsim`` (n rows each) as named arrays, world frame: the same quantities as the
        state's fields, vectorised, plus the tether load in world axes."""
        i = self.idx
        n = len(sensors)
        quat = sensors[:, i.cg_quat]
        tether = sensors[:, i.tether_force] - wrench[:, :3]
        touch = sensors[:, i.touch]
        return {
            "position_m": sensors[:, i.cg_pos],
            "quat": quat,
            "velocity_mps": sensors[:, i.cg_vel],
            "yaw_rad": yaw_many(quat),
            "hip_position_m": sensors[:, i.hip_pos],
            "hip_velocity_mps": sensors[:, i.hip_vel],
            "tether_force_flu_n": tether,
            "tether_force_world_n": rotate_many(quat, tether),
            "foot_positions_m": sensors[:, i.foot_pos].reshape(n, 2, 3),
            "foot_velocities_mps": sensors[:, i.foot_vel].reshape(n, 2, 3),
            "foot_forces_n": touch,
            "foot_contacts": touch > 0.0,
            "joint_angles_rad": sensors[:, i.joint_pos],
            "rotor_rpm": jsbsim[:, 0:4],
            "battery_voltage_v": jsbsim[:, 4],
        }

    def ground_force_n(self) -> float:
        """Vertical force of the ground on the feet in the last step (N), from MuJoCo's
        contacts."""
        m, d = self.model, self.data
        total = 0.0
        f6 = np.zeros(6)
        for k in range(d.ncon):
            mujoco.mj_contactForce(m, d, k, f6)
            frame = d.contact[k].frame.reshape(3, 3)
            total += float((frame.T @ f6[:3])[2])
        return abs(total)
