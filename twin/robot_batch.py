"""Many robots of one set-up in one process: their MuJoCo physics in one ``mujoco.batch.Batch``
(MuJoCo 4.2: the simulations stepped on a thread pool, bit-identical to a loop over one
``MjData`` each), each robot's force model, autopilot and onboard loop its own
(:class:`twin.robot.Robot`, one JSBSim ``FGFDMExec`` each: JSBSim has no batch mode).

A policy step of the batch is the one robot's (:meth:`twin.robot.Robot.policy_step`) with each
tick's physics stepped for all robots at once: every robot's force model and servo targets,
then one batch step, then every robot's readings, autopilot and onboard loop.  A robot steps as
it would alone, to the bit (``tests/twin/envs/test_batched.py``).

A robot leaves the batch to be reset (:meth:`twin.robot.Robot.reset` takes its plant's state
back into its own ``MjData``, where a training episode's start settles it alone) and comes
back with :meth:`RobotBatch.take`, which loads that state into its row; the others' rows are
not touched.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco.batch import Batch

from twin.cosim.plant import NO_SENSORS
from twin.robot import Robot

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # the batch's rows: what a step starts from


class RobotBatch:
    """``robots`` (of one set-up, built alone) stepped together; ``nthread``: the batch's
    threads (the caller's included); ``model_fields``: the MuJoCo model fields that may differ
    between the robots (a training env's randomised figures, as ``MjModel`` names them), each
    robot's own values copied into its simulation at :meth:`take`."""

    def __init__(
        self,
        robots: Sequence[Robot],
        *,
        nthread: int = 1,
        model_fields: Sequence[str] = (),
    ):
        if not robots:
            raise ValueError("a batch needs at least one robot")
        first = robots[0]
        for r in robots[1:]:
            if (r.dt_us, r.substeps, r.policy_ticks) != (
                first.dt_us,
                first.substeps,
                first.policy_ticks,
            ):
                raise ValueError("the robots of a batch share their tick, substeps and policy rate")
        self.robots = list(robots)
        self._plants = [r.plant for r in robots]
        model = first.plant.model
        self.batch = b = Batch(model, len(robots), nthread)
        self._fields = {name: b.expand(name) for name in model_fields}
        self._flags = b.expand("opt.disableflags")
        self._base_flags = int(model.opt.disableflags)
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._sensordata = b.bind("sensordata")
        self.actuator_force = b.bind("actuator_force")  # (n, nu), after each physics step
        self._rest = first.substeps - 1
        for j in range(len(robots)):
            self.take(j)

    def __len__(self) -> int:
        return len(self.robots)

    @property
    def nthread(self) -> int:
        return self.batch.nthread

    def take(self, j: int) -> None:
        """Robot ``j`` back into the batch: its plant's MuJoCo state (and its model's own
        figures) loaded into row ``j``, which the batch steps from now on."""
        plant = self._plants[j]
        m = plant.model
        for name, values in self._fields.items():
            values[j] = getattr(m, name)
        self._flags[j] = m.opt.disableflags
        mujoco.mj_getState(m, plant.data, self.batch.state[j], _STATE)
        plant.attach(self._qpos[j], self._qvel[j], self._ctrl[j])

    def physics(self) -> None:
        """One tick's MuJoCo steps of every robot (:meth:`twin.cosim.plant.Plant.physics`, at
        once): the first with the sensors, whose readings go to each plant's ``data`` (what
        its state and its leg model read), the rest without them."""
        b = self.batch
        b.step()
        sensors = self._sensordata
        for j, plant in enumerate(self._plants):
            plant.data.sensordata[:] = sensors[j]
        if self._rest:
            flags = self._flags
            flags[:] = self._base_flags | NO_SENSORS
            b.step(nstep=self._rest)
            flags[:] = self._base_flags

    def policy_step(
        self,
        actions: Sequence[np.ndarray],
        setpoints: Sequence[Sequence[tuple[tuple, tuple, bool, float]]],
        buffers: Sequence[tuple],
    ) -> list[np.ndarray | None]:
        """Every robot's :meth:`twin.robot.Robot.policy_step`, robot ``j`` with ``actions[j]``,
        ``setpoints[j]`` and ``buffers[j]`` (its ``sensors_out``, ``actuator_force_out``,
        ``actuators``, ``thrust_out``, ``readings_out``); returns their observations."""
        robots = self.robots
        for r in robots:
            if not r.plant.batched:
                raise ValueError("a robot of the batch was reset and not taken back (take)")
        for r, action, sps in zip(robots, actions, setpoints, strict=True):
            r._policy_begin(action, sps)
        force = self.actuator_force
        drives = [r._drive for r in robots]
        advances = [r._advance for r in robots]
        for i in range(robots[0].policy_ticks):
            for drive in drives:
                drive()
            self.physics()
            for j, advance in enumerate(advances):
                advance(i, setpoints[j][i], force[j], *buffers[j])
        return [r._policy_end() for r in robots]


__all__ = ["RobotBatch"]
