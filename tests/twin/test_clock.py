"""The twin's clock: rate dividers checked once, wall-clock pacing that counts falling behind."""

from __future__ import annotations

import pytest

from twin import clock
from twin.errors import InputError


def test_a_divider_is_a_whole_number_of_physics_steps() -> None:
    assert clock.divider(100, 1000, "mocap.rate_hz") == 10
    assert clock.divider(20, 1000, "rates.policy_hz") == 50
    assert clock.divider(1000, 1000, "physics") == 1


@pytest.mark.parametrize("rate_hz", [300.0, 3000.0, 0.0, -5.0])
def test_a_rate_that_is_not_a_whole_number_of_steps_is_bad_input(rate_hz: float) -> None:
    with pytest.raises(InputError, match=r"twin\.yaml: rates\.log_hz: .* Hz"):
        clock.divider(rate_hz, 1000, "rates.log_hz", "twin.yaml")


class _FakeClock:
    """perf_counter and sleep on a clock the test moves."""

    def __init__(self) -> None:
        self.now = 0.0
        self.slept = 0.0

    def perf_counter(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept += s
        self.now += s


def test_pacing_sleeps_when_ahead_and_counts_when_behind(monkeypatch) -> None:
    fake = _FakeClock()
    monkeypatch.setattr(clock.time, "perf_counter", fake.perf_counter)
    monkeypatch.setattr(clock.time, "sleep", fake.sleep)
    pacer = clock.Pacer(realtime=True, check_every_s=0.1)
    fake.now = 0.05
    pacer.tick(0.1)  # 50 ms ahead of the wall: it waits them out
    assert fake.slept == pytest.approx(0.05) and pacer.fell_behind == 0
    fake.now = 0.5
    pacer.tick(0.2)  # 300 ms behind, more than a check period
    assert pacer.fell_behind == 1
    free = clock.Pacer(realtime=False)
    free.tick(100.0)
    assert free.fell_behind == 0 and fake.slept == pytest.approx(0.05)
