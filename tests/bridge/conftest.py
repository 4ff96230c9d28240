"""Fixtures: the twin's vehicle and a ground station on loopback (twin.flights.groundstation)."""

from __future__ import annotations

import pytest

from twin.flights.groundstation import make_rig


@pytest.fixture
def rig():
    r = make_rig()
    yield r
    r.close()


@pytest.fixture
def px4_rig():
    r = make_rig("px4")
    yield r
    r.close()
