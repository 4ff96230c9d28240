"""The typed configuration of how a run is looked at (``configs/view.yaml``): the video's cameras
and overlay (``twin fly --video``) and the Rerun recording (``--rerun``), owned by the flights
that draw and record them."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from twin.config import default_config, load

_Pos = Annotated[float, Field(gt=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CameraView(_Strict):
    """One camera of the video: MuJoCo's free camera aimed at the robot from ``azimuth_deg``
    (0 looks along the world's +x, the walking direction, from behind; 90 along +y, from the
    robot's right side) and ``elevation_deg`` (negative: from above), following the robot."""

    name: str = Field(min_length=1)
    azimuth_deg: float
    elevation_deg: Annotated[float, Field(ge=-90.0, le=90.0)]
    # the robot's standing height (feet to the airframe's top) over the picture's height: the
    # camera's distance follows from it and the field of view; None: the video's setting
    robot_height_fraction: Annotated[float, Field(gt=0.0, lt=1.0)] | None = None


class VideoConfig(_Strict):
    fps: Annotated[int, Field(gt=0)]
    width_px: Annotated[int, Field(gt=0, multiple_of=2)]  # each view's; even for H.264 4:2:0
    height_px: Annotated[int, Field(gt=0, multiple_of=2)]
    robot_height_fraction: Annotated[float, Field(gt=0.0, lt=1.0)]
    overlay: bool  # time, segment, speed set and estimated, top left of the first view
    overlay_px: Annotated[int, Field(ge=6)]  # the overlay's font size
    views: list[CameraView] = Field(min_length=1, max_length=2)  # side by side, in this order

    @model_validator(mode="after")
    def _names_unique(self) -> VideoConfig:
        names = [v.name for v in self.views]
        if len(set(names)) != len(names):
            raise ValueError(f"view names must differ (got {names})")
        return self


class RerunConfig(_Strict):
    application_id: str = Field(min_length=1)
    # the bodies' poses, feet, contacts and arrows of a file recording (twin fly, twin legs
    # eval); the time series are recorded at the flight's log rate
    file_hz: _Pos
    # everything of a live stream (twin sitl, twin bridge): its cost to the real-time loop is
    # what `twin bench sitl --rerun` measures
    live_hz: _Pos
    # an arrow of the robot's weight is this long (ground forces, the tether load)
    weight_arrow_m: _Pos
    # samples go to Rerun in columns every batch_s of simulated time, one call per entity
    # (a live viewer sees them that much later)
    batch_s: _Pos


class ViewConfig(_Strict):
    video: VideoConfig
    rerun: RerunConfig


def load_view(path: Path | None = None) -> ViewConfig:
    """Read ``configs/view.yaml`` (or ``path``); a bad key or value is a one-line InputError."""
    return load(Path(path) if path is not None else default_config("view.yaml"), ViewConfig)
