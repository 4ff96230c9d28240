"""The twin's onboard loop on the real robot (``twin bridge``): live mocap in, the autopilot's
MAVLink link, the legs' servos out (the protocols are ``bridge``'s)."""

from __future__ import annotations

from pathlib import Path

from bridge.config import HardwareConfig
from twin.config import default_config, load


def load_hardware(path: Path | None = None) -> HardwareConfig:
    return load(Path(path) if path is not None else default_config("hardware.yaml"), HardwareConfig)
