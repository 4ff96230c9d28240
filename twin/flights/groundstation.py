"""A scripted ground station (pymavlink) on loopback with the twin's vehicle, stepped by its
user: send, step the simulated clock, read what came back, deterministically.  The tests of
``bridge`` and ``twin bench sitl`` fly with it."""

from __future__ import annotations

import socket
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bridge.mavlink.link import mavutil

GCS_SYSID, GCS_COMPID = 255, 190


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Rig:
    sitl: Any  # twin.flights.sitl.Sitl
    gcs: Any  # a pymavlink connection listening where the vehicle sends
    port: int

    @property
    def twin(self):
        return self.sitl.twin

    @property
    def vehicle(self):
        return self.sitl.vehicle

    def run(self, seconds: float, heartbeat: bool = True) -> list:
        """Step ``seconds`` of simulated time (the GCS's heartbeat every simulated second),
        and return every message that came back."""
        steps = round(seconds / self.twin.dt_s)
        per_s = round(1.0 / self.twin.dt_s)
        got = []
        for k in range(steps):
            if heartbeat and k % per_s == 0:
                self.heartbeat()
            self.sitl.step()
            if k % 50 == 0:
                got += self.drain()
        return got + self.drain()

    def heartbeat(self) -> None:
        self.gcs.mav.heartbeat_send(
            mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
        )

    def drain(self) -> list:
        out = []
        while (m := self.gcs.recv_msg()) is not None:
            if m.get_type() != "BAD_DATA":
                out.append(m)
        return out

    def command(self, cmd: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        self.gcs.mav.command_long_send(1, 1, cmd, 0, *p)

    def close(self) -> None:
        self.sitl.close()
        self.gcs.close()


def loopback_sitl(
    port: int,
    personality: str = "arducopter",
    *,
    key: bytes | None = None,
    seed: int = 0,
    tlog: Path | None = None,
):
    """The default twin served on ``udpout:127.0.0.1:PORT`` (a :class:`twin.flights.sitl.Sitl`)."""
    from twin.flights.sitl import Sitl, load_sitl
    from twin.robot import Robot
    from twin.settings import load_setup

    cfg = load_sitl()
    links = cfg.links.model_copy(update={"urls": [f"udpout:127.0.0.1:{port}"]})
    cfg = cfg.model_copy(update={"personality": personality, "links": links})
    return Sitl(Robot(load_setup(), seed=seed), cfg, tlog=tlog, key=key)


def make_rig(personality: str = "arducopter", key: bytes | None = None, seed: int = 0) -> Rig:
    """The default twin served on a free loopback port, and a ground station listening there."""
    port = free_udp_port()
    gcs = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", source_system=GCS_SYSID, source_component=GCS_COMPID
    )
    return Rig(loopback_sitl(port, personality, key=key, seed=seed), gcs, port)


def acks(msgs, command: int) -> list[int]:
    return [m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == command]


def of(msgs, kind: str) -> list:
    return [m for m in msgs if m.get_type() == kind]


class Served:
    """``sitl`` flown paced to the wall clock in a thread, for a real peer (MAVProxy, MAVSDK)
    to fly; use as a context manager, which stops it."""

    def __init__(self, sitl, on_step=None):
        import threading

        self.sitl = sitl
        self._on_step = on_step  # Sitl.run's: called after each step (a live stream's)
        self._stop = False
        self.figures: dict | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        try:
            self.figures = self.sitl.run(
                None, realtime=True, should_stop=lambda: self._stop, on_step=self._on_step
            )
        except BaseException as exc:  # noqa: BLE001 - reported to the test by __exit__
            self.error = exc

    def __enter__(self) -> Served:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop = True
        self._thread.join()
        if self.error is not None:
            raise self.error
