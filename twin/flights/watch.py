"""What looks at a flight of ``twin fly``: the video (``--video``) and the Rerun recording
(``--rerun``), both fed by the flight's frame callback, the recording's time series from the
flight's record when it is done."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from legs.env import PseudoLocomotionEnv
    from legs.evaluate import StepHook
    from twin.flights.fly import FlightRecord
    from twin.flights.rerun_log import RobotRecording
    from twin.flights.video import VideoWriter
    from twin.flights.view_config import RerunConfig, ViewConfig
    from twin.robot import Robot
    from twin.settings import Setup


class FlightWatch:
    """The video and the recording of one flight: pass :attr:`frame_every` and
    :meth:`on_frame` to :func:`twin.flights.fly.fly`, then :meth:`finish` with its record;
    :meth:`close` in a ``finally``.  Each starts at the first frame (the robot as built), so
    a flight that fails before it leaves no empty file."""

    def __init__(
        self,
        setup: Setup,
        view: ViewConfig,
        folder: Path,
        *,
        video: bool,
        rerun: bool,
    ):
        self.setup, self.view, self.folder = setup, view, folder
        self.video_path = folder / "flight.mp4" if video else None
        self.rerun_path = folder / "flight.rrd" if rerun else None
        # in the robot's ticks, each checked whole; the frame callback at their greatest common
        # divisor (gcd(a, 0) = a: one alone)
        self._video_every = setup.ticks(view.video.fps, "video.fps (view config)") if video else 0
        self._rerun_every = (
            setup.ticks(view.rerun.file_hz, "rerun.file_hz (view config)") if rerun else 0
        )
        self.frame_every = math.gcd(self._video_every, self._rerun_every)
        self.writer: VideoWriter | None = None
        self.recording: RobotRecording | None = None
        self._ref = None
        self._k = 0

    def on_frame(self, robot: Robot) -> None:
        """The flight's frame callback: every :attr:`frame_every` ticks, from tick 0."""
        k, self._k = self._k, self._k + self.frame_every
        if self._video_every and k % self._video_every == 0:
            self._capture(robot, k)
        if self._rerun_every and k % self._rerun_every == 0:
            if self.recording is None:
                from twin.flights.rerun_log import RobotRecording

                self.recording = RobotRecording.to_file(
                    self.rerun_path, robot.plant.model, self.view.rerun, weight_n=robot.weight_n()
                )
            self.recording.log_robot(robot, scalars=False)
            state = robot.state
            if state is not None:  # the rotors are not in the flight's record: here
                from twin.flights.rerun_log import rotor_thrusts

                self.recording.log_scalars(
                    robot.time_us * 1e-6, rotor_thrusts(robot, state.rotor_rpm)
                )

    def _capture(self, robot: Robot, k: int) -> None:
        from twin.flights.video import VideoWriter, overlay_text

        if self.writer is None:
            self.writer = VideoWriter(
                robot.plant.model, robot.plant.data, self.video_path, self.view.video
            )
            self._ref = self.setup.reference(robot.dt_s)
        ref = self._ref
        i = min(k, ref.n - 1)
        segment = self.setup.scenario.segments[int(ref.segment[i])].name
        self.writer.capture(
            overlay_text(robot.time_us * 1e-6, segment, ref.speed_mps[i], robot.v_forward_est)
        )

    def finish(self, rec: FlightRecord) -> dict[str, object]:
        """The recording's time series from the flight's record (at the log rate), then both
        closed; what the summary reports of them."""
        out: dict[str, object] = {}
        if self.recording is not None:
            log_every = self.setup.ticks(self.setup.twin.rates.log_hz, "rates.log_hz")
            names = [s.name for s in self.setup.scenario.segments]
            send_flight_series(self.recording, rec, names, log_every)
        self.close()
        if self.writer is not None:
            out |= {
                "video": str(self.video_path),
                "video_frames": self.writer.frames,
                "video_views": self.writer.views,
            }
        if self.recording is not None:
            out |= {"rerun": str(self.rerun_path), "rerun_frames": self.recording.frames}
        return out

    def close(self) -> None:
        try:
            if self.writer is not None:
                self.writer.close()
        finally:
            if self.recording is not None:
                self.recording.close()


def send_flight_series(
    recording: RobotRecording, rec: FlightRecord, segment_names: list[str], every: int
) -> None:
    """A flight's time series, every ``every``-th tick of its record: the forward velocity set,
    true and estimated (the estimate at the policy's steps, as the policy read it), pitch, the
    hip's height, the tether load, the ground's force on each foot, JSBSim's thrust; and the
    segments as text events."""
    n = len(rec.log_t_s)
    idx = np.arange(0, n, every)
    t = rec.log_t_s[idx]
    q = rec.cg_quat[idx]
    # aero.frames.quat_to_euler's pitch, vectorised
    pitch = np.degrees(np.arcsin(np.clip(2 * (q[:, 0] * q[:, 2] - q[:, 3] * q[:, 1]), -1, 1)))
    series = {
        "velocity/set_mps": rec.ref.speed_mps[idx],
        "velocity/true_mps": rec.v_true_step_mps[idx],
        "pitch_deg": pitch,
        "height/hip_m": rec.hip_pos_m[idx, 2],
        "height/set_m": rec.ref.position_m[idx, 2],
        "tether_load_n": np.linalg.norm(rec.load_world_n[idx], axis=1),
        "thrust_n": rec.thrust_n[idx],
        "ground_force_n/L": rec.foot_force_n[idx, 0],
        "ground_force_n/R": rec.foot_force_n[idx, 1],
    }
    recording.send_series(t, series)
    recording.send_series(rec.policy_tick * rec.dt_s, {"velocity/estimate_mps": rec.v_est_mps})
    seg = rec.ref.segment
    starts = np.flatnonzero(np.r_[True, seg[1:] != seg[:-1]])
    for k in starts:
        recording.log_event(k * rec.dt_s, f"segment {segment_names[int(seg[k])]}")


class EvalRecordings:
    """``twin legs eval --rerun``: a recording of each speed's walk on the paper's env
    (``eval_<speed>mps.rrd`` in the run folder, beside its ``feet_<speed>mps.csv``), a
    sample per policy step: the bodies, feet, contacts and ground forces, and the body's
    speed, pitch and height.  Pass :meth:`hook` as ``legs.evaluate.evaluate``'s ``on_step``."""

    def __init__(self, folder: Path, cfg: RerunConfig):
        self.folder, self.cfg = folder, cfg
        self.paths: list[Path] = []
        self._rec: RobotRecording | None = None

    def hook(self, speed_mps: float) -> StepHook:
        self.close()
        path = self.folder / f"eval_{speed_mps:g}mps.rrd"
        steps = [0]

        def on_step(env: PseudoLocomotionEnv, info: dict) -> None:
            import mujoco

            from aero.frames import quat_to_euler
            from aero.quadrotor import G0_MPS2
            from twin.flights.rerun_log import RobotRecording

            legs = env.legs
            if self._rec is None:
                weight_n = mujoco.mj_getTotalmass(legs.model) * G0_MPS2
                self._rec = RobotRecording.to_file(path, legs.model, self.cfg, weight_n=weight_n)
                self.paths.append(path)
            steps[0] += 1
            t_s = steps[0] * env.dt
            data = legs.data
            base = self._rec.root_id
            pitch = math.degrees(quat_to_euler(data.xquat[base])[1])
            self._rec.log_scene(t_s, data)
            self._rec.log_scalars(
                t_s,
                {
                    "velocity/true_mps": float(info["v_body_mps"]),
                    "pitch_deg": pitch,
                    "height/hip_m": float(data.xpos[base][2]),
                },
            )

        return on_step

    def close(self) -> None:
        if self._rec is not None:
            self._rec.close()
            self._rec = None
