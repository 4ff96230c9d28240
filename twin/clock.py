"""The twin's one clock: integer microseconds of simulated time, rate dividers checked once, and
wall-clock pacing that says when a loop falls behind (DESIGN.md, Time).  Every loop uses it:
``twin fly``, the benches, and later ``twin sitl``."""

from __future__ import annotations

import time

from twin.errors import InputError

US_PER_S = 1_000_000


def divider(rate_hz: float, dt_us: int, what: str, source: object = "config") -> int:
    """Physics steps per period of a loop at ``rate_hz``: a whole number, or bad input naming
    ``source`` (the file) and ``what`` (the key)."""
    if rate_hz <= 0:
        raise InputError(f"{source}: {what}: {rate_hz:g} Hz must be > 0")
    n = US_PER_S / rate_hz / dt_us
    if abs(n - round(n)) > 1e-9 or round(n) < 1:
        raise InputError(
            f"{source}: {what}: {rate_hz:g} Hz is not a whole number of {dt_us} us ticks"
        )
    return round(n)


class Pacer:
    """Paces a loop to the wall clock (``realtime``) or lets it run free, and counts the checks
    that found it behind by more than one check period.  Call :meth:`tick` with the simulated
    time every ``check_every_s`` of simulated time or so."""

    def __init__(self, *, realtime: bool, check_every_s: float = 0.1):
        self.realtime = realtime
        self.check_every_s = check_every_s
        self.fell_behind = 0
        self._wall0 = time.perf_counter()

    def restart(self) -> None:
        self._wall0 = time.perf_counter()
        self.fell_behind = 0

    def elapsed_s(self) -> float:
        return time.perf_counter() - self._wall0

    def tick(self, sim_s: float) -> None:
        if not self.realtime:
            return
        ahead = sim_s - self.elapsed_s()
        if ahead > 0:
            time.sleep(ahead)
        elif ahead < -self.check_every_s:
            self.fell_behind += 1
