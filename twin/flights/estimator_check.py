"""The velocity estimator held to its bars in a flight (``twin fly --check``, ``twin legs
check``): its consistency, RMSE and lag over the flight's walking part, from what the flight
recorded (``twin.onboard.consistency.velocity_consistency``) against ``bars.estimator``.

A check of many flights (``twin legs check``) holds its NEES and NIS intervals at
``bars.estimator.interval_probability`` for all of them together: each flight's at the
probability that keeps the whole family's (:func:`for_flights`; a consistent filter would
otherwise fail one of sixteen 95 % intervals more often than not).  It reports the flights'
figures pooled (:func:`pooled`: the samples of every flight, where a filter a little wrong on
each flight shows).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from twin.onboard.consistency import (
    chi2_mean_interval,
    gated_chi2_mean_interval,
    inside,
    velocity_consistency,
)
from twin.settings import EstimatorBarsConfig

if TYPE_CHECKING:  # the flight's modules (the simulators) are not needed to judge a summary
    from twin.flights.fly import FlightRecord

NIS_DOF = 3  # a mocap frame's position


def flight_consistency(rec: FlightRecord, probability: float) -> dict[str, Any]:
    """The estimator's figures over the flight's walking part (the legs walking: the same
    window as the summary's ``flight``), or over the whole flight where nothing walks: the
    forward velocity the policy read (its NEES 1 dof) and the NIS of the mocap frames the
    filter accepted, captured in the window."""
    n = len(rec.v_true_step_mps)
    walking = ~np.asarray(rec.ref.stand[:n], bool)
    window = "walking" if walking.any() else "whole flight"
    mask = walking if walking.any() else np.ones(n, bool)
    pmask = mask[rec.policy_tick]
    steps = np.flatnonzero(mask)
    # each frame's capture time to its physics step (fly.py's summary takes the same)
    k = np.clip(np.round(rec.nis[:, 0] / rec.dt_s).astype(int), 0, max(n - 1, 0))
    nis = rec.nis[mask[k], 1] if len(rec.nis) and n else np.zeros(0)
    figs = velocity_consistency(
        rec.policy_tick[pmask] * rec.dt_s,
        rec.v_est_mps[pmask],
        rec.v_true_mps[pmask],
        rec.v_std_mps[pmask],
        nis,
        t_true_s=steps * rec.dt_s,
        v_true_fine=rec.v_true_step_mps[steps],
        nis_dof=NIS_DOF,
        probability=probability,
        nis_gate_probability=rec.nis_gate_probability,
    )
    return {"window": window, "interval_probability": probability} | figs


def _pct(p: float) -> str:
    return f"{100.0 * p:g} %"


def _num(figs: dict[str, Any], key: str) -> float:
    v = figs.get(key)
    return math.nan if v is None else float(v)


def _nis_interval(figs: dict[str, Any], n: float, probability: float) -> tuple[float, float]:
    """The NIS interval of ``n`` frames that passed the gate ``figs`` were taken behind."""
    gate = figs.get("nis_gate_probability", 1.0)
    return gated_chi2_mean_interval(NIS_DOF, n, gate, probability)


def each_probability(family: float, flights: int) -> float:
    """Each interval's probability that holds all ``2 x flights`` NEES and NIS intervals of
    ``flights`` flights at ``family`` (Bonferroni, ``1 - (1 - p) / m``); one flight's its own
    (``twin fly --check``'s)."""
    return family if flights <= 1 else 1.0 - (1.0 - family) / (2 * flights)


def for_flights(figs: dict[str, Any], flights: int) -> dict[str, Any]:
    """:func:`flight_consistency`'s ``figs`` as one of ``flights`` flights judged together:
    the NEES and NIS intervals at the probability that holds all ``2 x flights`` of them at
    the figures' own (Bonferroni, ``1 - (1 - p) / m``, whatever their dependence), with
    ``family_probability`` that one and ``flights``; for one flight, ``figs`` as they are."""
    if flights <= 1 or not figs:
        return figs
    family = float(figs["interval_probability"])
    each = each_probability(family, flights)
    return figs | {
        "interval_probability": each,
        "family_probability": family,
        "flights": flights,
        "nees_interval": list(chi2_mean_interval(1, _num(figs, "nees_effective_samples"), each)),
        "nis_interval": list(_nis_interval(figs, _num(figs, "nis_samples"), each)),
    }


def pooled(flights: list[dict[str, Any]], probability: float) -> dict[str, Any]:
    """The NEES and NIS of ``flights`` (:func:`flight_consistency`'s figures each) pooled:
    each flight's mean weighted by the independent samples it is worth (the NEES's effective
    samples, the NIS's frames), with the ``probability`` interval of that many; NaN where a
    flight gave none, or the flights had different gates; ``each_probability`` each flight's
    intervals' in the check (:func:`each_probability`)."""

    def pool(key: str, weight: str) -> tuple[float, float]:
        means = np.array([_num(f, f"{key}_mean") for f in flights])
        n = np.array([_num(f, weight) for f in flights])
        if not (len(flights) and np.all(np.isfinite(means) & np.isfinite(n) & (n > 0))):
            return math.nan, 0.0
        return float((means * n).sum() / n.sum()), float(n.sum())

    nees_mean, nees_n = pool("nees", "nees_effective_samples")
    nis_mean, nis_n = pool("nis", "nis_samples")
    if len({f.get("nis_gate_probability", 1.0) for f in flights}) > 1:  # (one filter's gate)
        nis_mean, nis_n = math.nan, 0.0
    return {
        "flights": len(flights),
        "interval_probability": probability,
        "each_probability": each_probability(probability, len(flights)),
        "nees_mean": nees_mean,
        "nees_interval": list(chi2_mean_interval(1, nees_n, probability)),
        "nees_samples": nees_n,
        "nis_mean": nis_mean,
        "nis_interval": list(_nis_interval(flights[0] if flights else {}, nis_n, probability)),
        "nis_samples": nis_n,
    }


def estimator_bars(figs: dict[str, Any], bars: EstimatorBarsConfig) -> dict[str, bool]:
    """Each bar of :func:`flight_consistency`'s figures (or :func:`for_flights`'), named as
    the tables print them; a figure the flight could not give (no samples, no lag told: NaN or
    None) fails."""

    def interval(key: str) -> tuple[float, float]:
        lo, hi = figs.get(key) or (None, None)
        return (math.nan if lo is None else lo, math.nan if hi is None else hi)

    rmse, lag = _num(figs, "velocity_rmse_mps"), _num(figs, "velocity_lag_ms")
    p = _pct(bars.interval_probability)
    if figs.get("flights"):  # one of the check's flights
        p = f"{p} over the check's flights"
    return {
        f"estimator mean NEES inside its {p} interval": inside(
            _num(figs, "nees_mean"), interval("nees_interval")
        ),
        f"estimator mean NIS inside its {p} interval": inside(
            _num(figs, "nis_mean"), interval("nis_interval")
        ),
        f"estimator velocity RMSE <= {bars.velocity_rmse_mps:g} m/s": math.isfinite(rmse)
        and rmse <= bars.velocity_rmse_mps,
        f"estimator |lag| <= {bars.velocity_lag_ms:g} ms": math.isfinite(lag)
        and abs(lag) <= bars.velocity_lag_ms,
    }


def consistency_line(figs: dict[str, Any]) -> str:
    """One line of the figures, for the commands' tables."""

    def f(v: Any, fmt: str) -> str:
        return "-" if v is None or not math.isfinite(v) else format(v, fmt)

    def iv(key: str) -> str:
        lo, hi = figs.get(key) or (None, None)
        return f"[{f(lo, '.2f')}, {f(hi, '.2f')}]"

    return (
        f"estimator ({figs['window']}, {figs['nees_samples']} estimates, "
        f"{figs['nis_samples']} frames): RMSE {f(figs['velocity_rmse_mps'], '.4f')} m/s, "
        f"lag {f(figs['velocity_lag_ms'], '.1f')} ms, "
        f"NEES {f(figs['nees_mean'], '.2f')} {iv('nees_interval')}, "
        f"NIS {f(figs['nis_mean'], '.2f')} {iv('nis_interval')} "
        f"({_pct(figs['interval_probability'])})"
    )


def add_to_summary(summary: dict[str, Any], rec: FlightRecord, bars: EstimatorBarsConfig) -> None:
    """``summary['estimator']['consistency']`` (:func:`flight_consistency`) and its bars in
    ``summary['bars']``: what both commands add to a ``twin fly`` summary."""
    figs = flight_consistency(rec, bars.interval_probability)
    summary["estimator"]["consistency"] = figs
    summary["bars"] |= estimator_bars(figs, bars)
