"""A walking body's motion and its accelerometer, generated outside the project's models for the
estimator's tests: forward at 0.5 m/s with a 1.5 Hz sway and a 20 ms half-sine foot strike at a
cadence, integrated as the plant does (semi-implicit Euler at 1 kHz, each acceleration held over
its step), yawing slowly."""

from __future__ import annotations

import numpy as np

DT_US = 1000  # the twin's 1 kHz physics and IMU
G = 9.80665


def walking_body(seconds: float, seed: int, *, strike_mps2: float, strike_period_s: float):
    """(times us, position, velocity, yaw, attitude w x y z, specific force body FLU) at 1 kHz;
    a strike of ``strike_mps2`` every ``strike_period_s``, its direction drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    n = round(seconds * 1e6 / DT_US)
    h = DT_US / 1e6
    t = np.arange(n) * h
    acc = np.zeros((n, 3))
    acc[:, 0] = 0.3 * np.cos(2 * np.pi * 1.5 * t)
    acc[:, 2] = 0.2 * np.sin(2 * np.pi * 1.5 * t)
    phase = np.mod(t, strike_period_s)
    jolt = (phase < 0.02) * np.sin(np.pi * phase / 0.02)
    acc += strike_mps2 * jolt[:, None] * rng.normal([0.3, 0.1, 1.0], 0.1, size=3)
    pos, vel = np.zeros((n, 3)), np.zeros((n, 3))
    vel[0] = (0.5, 0.0, 0.0)
    pos[0] = (0.0, 0.0, 1.0)
    for k in range(n - 1):
        vel[k + 1] = vel[k] + h * acc[k]
        pos[k + 1] = pos[k] + h * vel[k + 1]
    yaw = 0.2 * t
    quat = np.stack([np.cos(yaw / 2), 0 * t, 0 * t, np.sin(yaw / 2)], axis=1)  # about z
    c, s = np.cos(yaw), np.sin(yaw)
    a_rel = acc - np.array([0.0, 0.0, -G])  # specific force, world
    f_body = np.stack([c * a_rel[:, 0] + s * a_rel[:, 1], -s * a_rel[:, 0] + c * a_rel[:, 1],
                       a_rel[:, 2]], axis=1)  # fmt: skip
    return np.arange(n) * DT_US, pos, vel, yaw, quat, f_body
