"""Plots of a ``twin fly`` run: body path and speed, estimated against true velocity, the feet,
and thrust with the tether load.  Pure functions of the recorded flight."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from twin.flights.fly import FlightRecord

_FOOT = ("left", "right")
FOOT_WINDOW_S = 3.0  # foot speed is shown over this much of each walking segment's steady part


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _segment_spans(rec: FlightRecord, names: list[str]):
    seg = rec.ref.segment
    for i, name in enumerate(names):
        idx = np.flatnonzero(seg == i)
        if len(idx):
            yield name, idx[0] * rec.dt_s, (idx[-1] + 1) * rec.dt_s


def _shade_segments(ax, rec: FlightRecord, names: list[str]) -> None:
    for j, (name, t0, t1) in enumerate(_segment_spans(rec, names)):
        if j % 2:
            ax.axvspan(t0, t1, color="0.92", zorder=0)
        ax.text((t0 + t1) / 2, 1.0, name, transform=ax.get_xaxis_transform(), ha="center",
                va="bottom", fontsize=7)  # fmt: skip


def plot_path_and_speed(rec: FlightRecord, names: list[str], out_png: Path) -> Path:
    plt = _plt()
    t = np.arange(rec.ref.n) * rec.dt_s
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(12, 4.2))
    a0.plot(rec.ref.position_m[:, 0], rec.ref.position_m[:, 1], "k--", lw=1, label="reference")
    a0.plot(rec.hip_pos_m[:, 0], rec.hip_pos_m[:, 1], lw=1.2, label="hip (true)")
    a0.set_xlabel("x (m)")
    a0.set_ylabel("y (m, left)")
    a0.set_aspect("equal", adjustable="datalim")
    a0.legend(fontsize=8)
    a0.set_title("Body path (top view)", fontsize=10)
    speed = np.hypot(rec.hip_vel_mps[:, 0], rec.hip_vel_mps[:, 1])
    a1.plot(t, speed, lw=0.6, alpha=0.7, label="hip speed (true)")
    a1.plot(t, rec.ref.speed_mps, "k--", lw=1, label="reference")
    a1.set_xlabel("t (s)")
    a1.set_ylabel("speed (m/s)")
    _shade_segments(a1, rec, names)
    a1.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png


def plot_velocity_estimate(rec: FlightRecord, names: list[str], out_png: Path) -> Path:
    plt = _plt()
    t = rec.policy_tick * rec.dt_s
    err = rec.v_est_mps - rec.v_true_mps
    fig, (a0, a1) = plt.subplots(2, 1, figsize=(12, 5.5), sharex=True)
    a0.plot(t, rec.v_true_mps, lw=1, label="true (CG, along heading)")
    a0.plot(t, rec.v_est_mps, lw=1, label="estimated (what the policy reads)")
    a0.set_ylabel("forward velocity (m/s)")
    a0.legend(fontsize=8, loc="upper left")
    _shade_segments(a0, rec, names)
    rmse = float(np.sqrt(np.mean(err**2))) if len(err) else float("nan")
    a1.plot(t, err, lw=0.8, color="C3")
    a1.axhline(0, color="k", lw=0.5)
    a1.set_ylabel("error (m/s)")
    a1.set_xlabel("t (s)")
    a1.set_title(f"estimate - truth at the policy rate, RMSE {rmse:.4f} m/s", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png


def along_path_m(rec: FlightRecord) -> np.ndarray:
    """Each foot's place along the reference's path at every physics step, (n, 2) m: the
    path's length to the reference point there plus the foot's offset from it along the
    heading then.  On a straight flight from the start, the foot's x; after a turn, the way
    walked (a foot standing still stays put, to the few mm its offset turns with the
    heading over a stance)."""
    ref = rec.ref
    arc = np.concatenate([[0.0], np.cumsum(np.abs(ref.speed_mps[:-1]) * ref.dt_s)])
    heading = np.stack([np.cos(ref.yaw_rad), np.sin(ref.yaw_rad)], axis=1)  # (n, 2)
    offset = rec.foot_pos_m[:, :, :2] - ref.position_m[:, None, :2]
    return arc[:, None] + np.einsum("nfi,ni->nf", offset, heading)


def plot_feet(rec: FlightRecord, names: list[str], walking: list[int], out_png: Path) -> Path:
    """Per walking segment: foot height against its place along the path (the paper's Fig. 5,
    foot x there) and foot speed with contact shaded over the first seconds of its steady
    part."""
    plt = _plt()
    rows = [i for i in walking if (rec.ref.segment == i).any()] or [0]
    along = along_path_m(rec)
    fig, axes = plt.subplots(len(rows), 2, figsize=(12, 2.3 * len(rows)), squeeze=False)
    for (a0, a1), i in zip(axes, rows, strict=True):
        mask = (rec.ref.segment == i) & rec.ref.steady
        idx = np.flatnonzero(mask)
        for f, name in enumerate(_FOOT):
            a0.plot(along[idx, f], rec.foot_pos_m[idx, f, 2] * 1000, lw=0.8, label=name)
        a0.set_ylabel("foot z (mm)")
        a0.set_title(f"{names[i]}: foot trajectories (steady part)", fontsize=9)
        n = min(len(idx), round(FOOT_WINDOW_S / rec.dt_s))
        w = idx[:n]
        t = w * rec.dt_s
        for f, name in enumerate(_FOOT):
            speed = np.linalg.norm(rec.foot_vel_mps[w, f], axis=1)
            a1.plot(t, speed, lw=0.8, label=f"{name} foot speed")
            c = rec.contact[w, f]
            a1.fill_between(t, 0, 1, where=c, transform=a1.get_xaxis_transform(),
                            color=f"C{f}", alpha=0.12, lw=0)  # fmt: skip
        a1.set_ylabel("foot speed (m/s)")
        a1.set_title("foot speed, contact shaded", fontsize=9)
    axes[-1, 0].set_xlabel("foot along the path (m)")
    axes[-1, 1].set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png


def plot_thrust_and_load(rec: FlightRecord, names: list[str], weight_n: float, out_png: Path):
    plt = _plt()
    t = np.arange(rec.ref.n) * rec.dt_s
    fig, (a0, a1) = plt.subplots(2, 1, figsize=(12, 5.5), sharex=True)
    a0.plot(rec.log_t_s, rec.thrust_n, lw=1, label="total rotor thrust")
    a0.axhline(weight_n, color="k", ls="--", lw=0.8, label=f"robot weight {weight_n:.2f} N")
    a0.set_ylabel("thrust (N)")
    a0.legend(fontsize=8, loc="upper left")
    _shade_segments(a0, rec, names)
    load = np.linalg.norm(rec.load_world_n, axis=1)
    a1.plot(t, load, lw=0.5, label="|tether load| (legs on airframe)")
    a1.plot(t, -rec.load_world_n[:, 2], lw=0.5, alpha=0.7, label="downward component")
    a1.set_ylabel("load (N)")
    a1.set_xlabel("t (s)")
    a1.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png
