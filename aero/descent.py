"""The propeller's thrust and power coefficients below J = 0 (axial descent), derived from its
own table above J = 0 with momentum theory and the measured vortex-ring-state inflow.

JSBSim's FGPropeller reads C_T and C_P at the advance ratio J = V / (n D), V the air's speed
along the shaft (negative when the rotor moves down its thrust axis, as in descent); below the
first row of a table FGTable holds the first value, so a table that starts at J = 0 gives a
descending rotor no more thrust than a hovering one.  A fixed-pitch rotor at a given rotor speed
gains thrust in slow descent because less air flows down through the disc: the blades meet it
at a larger angle of attack.  This module writes that branch of the tables:

* Blade element: C_T and C_P are smooth functions of the total inflow through the disc,
  phi = (V + v_i) / (n D), not of J alone (Leishman, Principles of Helicopter Aerodynamics,
  2nd ed. 2006, ch. 3: C_T = (sigma a / 2) (theta / 3 - lambda / 2) for uniform inflow).  The
  table's rows at J >= 0 give phi through momentum theory in climb,
  v_i = -V / 2 + sqrt((V / 2)^2 + v_h^2), v_h = n D sqrt(2 C_T / pi); a straight line fitted
  through the near-hover rows (J <= FIT_J_MAX, blades well below stall) gives dC/dphi.
* Inflow in descent: momentum theory has no solution in the vortex ring and turbulent wake
  states (-2 < V / v_h < 0); there the measured induced velocity is used, Young's fit to flight
  and wind-tunnel data as given by Leishman (ch. 2):
  v_i / v_h = kappa + k1 x + k2 x^2 + k3 x^3 + k4 x^4, x = V / v_h, with kappa = 1 (so that the
  curve meets hover at the table's own v_h, as Hoffmann, Huang, Waslander and Tomlin use it,
  AIAA GNC 2007, "Quadrotor helicopter flight dynamics and control: theory and experiment").
  Below x = -2 (windmill brake state) momentum theory again: v_i = -V / 2 - sqrt((V/2)^2 - v_h^2).
* The branch ends where phi reaches 0 (ideal autorotation: no net flow through the disc, the
  blades at their geometric pitch, near stall); FGTable holds that last row for faster descent,
  a cap instead of an extrapolation past stall.

Known limits (written in the model's README): the vortex ring state's thrust fluctuations and
its loss of heave damping (Johnson, NASA/TM-2005-213477) are not modelled, only the mean inflow;
the linear C(phi) is a first-order blade-element model of a rotor whose twist and stall are not
known beyond the manufacturer's table.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

PROP_XML = Path(__file__).resolve().parent / "models" / "engine" / "DJI_9450.xml"

# the near-hover rows the blade-element slope is fitted to (J up to 0.25: the inflow angle at
# 3/4 radius changes by under 3 deg from hover, far from stall)
FIT_J_MAX = 0.25
# Young's vortex-ring-state fit (Leishman, ch. 2), kappa = 1 (see the module docstring)
VRS_KAPPA = 1.0
VRS_K = (-1.125, -1.372, -1.718, -0.655)
# the descent branch's J step (the table's own spacing above J = 0 is 0.02-0.03)
J_STEP = 0.025


def table(name: str, path: Path = PROP_XML) -> np.ndarray:
    """One propeller table (rows J, C) as written in the XML."""
    for t in ET.parse(path).getroot().iter("table"):
        if t.get("name") == name:
            rows = [r.split() for r in (t.findtext("tableData") or "").strip().splitlines()]
            return np.array([[float(a), float(b)] for a, b in rows])
    raise ValueError(f"{path} has no table {name}")


def induced_ratio(x: float) -> float:
    """Induced velocity over the hover induced velocity, v_i / v_h, at axial speed x = V / v_h
    (positive in climb): momentum theory in climb and in the windmill brake state, Young's fit
    between (vortex ring and turbulent wake states)."""
    if x >= 0.0:
        return -x / 2.0 + math.sqrt(x * x / 4.0 + 1.0)
    if x <= -2.0:
        return -x / 2.0 - math.sqrt(x * x / 4.0 - 1.0)
    k1, k2, k3, k4 = VRS_K
    return VRS_KAPPA + k1 * x + k2 * x**2 + k3 * x**3 + k4 * x**4


def _vh_nd(ct: float) -> float:
    """Hover induced velocity over n D for a thrust coefficient C_T = T / (rho n^2 D^4):
    T = 2 rho A v_h^2 with A = pi D^2 / 4."""
    return math.sqrt(2.0 * max(ct, 0.0) / math.pi)


def inflow(j: float, ct: float) -> float:
    """Total inflow through the disc over n D, phi = (V + v_i) / (n D), at advance ratio j and
    thrust coefficient ct."""
    vh = _vh_nd(ct)
    return j + vh * induced_ratio(j / vh)


def blade_element_fit(ct_rows: np.ndarray, cp_rows: np.ndarray) -> dict[str, float]:
    """Straight lines C_T(phi), C_P(phi) through the table's near-hover rows (least squares)."""
    sel = ct_rows[:, 0] <= FIT_J_MAX + 1e-9
    phi = np.array([inflow(j, ct) for j, ct in ct_rows[sel]])
    ct_slope, ct_0 = np.polyfit(phi, ct_rows[sel, 1], 1)
    cp_j = np.interp(ct_rows[sel, 0], cp_rows[:, 0], cp_rows[:, 1])
    cp_slope, cp_0 = np.polyfit(phi, cp_j, 1)
    return {"ct_slope": ct_slope, "ct_0": ct_0, "cp_slope": cp_slope, "cp_0": cp_0}


def descent_rows(path: Path = PROP_XML) -> list[tuple[float, float, float]]:
    """(J, C_T, C_P) rows below J = 0, from J = -J_STEP down to where the inflow reaches 0,
    continuous with the table at J = 0 (the fitted lines are offset to pass through its first
    row, so that the branch starts where the table does)."""
    ct_rows = table("C_THRUST", path)
    cp_rows = table("C_POWER", path)
    ct_rows = ct_rows[ct_rows[:, 0] >= 0.0]
    cp_rows = cp_rows[cp_rows[:, 0] >= 0.0]
    fit = blade_element_fit(ct_rows, cp_rows)
    ct0, cp0 = float(ct_rows[0, 1]), float(cp_rows[0, 1])
    phi0 = inflow(0.0, ct0)
    rows: list[tuple[float, float, float]] = []
    k = 1
    while True:
        j = -k * J_STEP
        ct = ct0
        for _ in range(200):  # C_T sets v_h, which sets the inflow: a contraction, ~10 passes
            phi = inflow(j, ct)
            new = ct0 + fit["ct_slope"] * (max(phi, 0.0) - phi0)
            if abs(new - ct) < 1e-12:
                break
            ct = new
        phi = inflow(j, ct)
        cp = cp0 + fit["cp_slope"] * (max(phi, 0.0) - phi0)
        rows.append((j, ct, cp))
        if phi <= 0.0:
            break
        k += 1
    return rows[::-1]


_ROW = "      {j:.4f}\t{c:.4f}\n"


def write_tables(path: Path = PROP_XML) -> None:
    """Rewrite the rows below J = 0 of both tables in the propeller file (rows at J >= 0, the
    manufacturer's, are kept as they are)."""
    rows = descent_rows(path)
    text = path.read_text()
    for name, col in (("C_THRUST", 1), ("C_POWER", 2)):
        pat = re.compile(
            rf'(<table name="{name}" type="internal">\s*<tableData>\n)(.*?)(\s*</tableData>)',
            re.S,
        )
        m = pat.search(text)
        if m is None:
            raise ValueError(f"{path}: no table {name}")
        kept = [ln for ln in m.group(2).splitlines() if ln.strip() and float(ln.split()[0]) >= 0]
        new = "".join(_ROW.format(j=r[0], c=r[col]) for r in rows) + "\n".join(kept)
        text = text[: m.start(2)] + new + text[m.end(2) :]
    path.write_text(text)


if __name__ == "__main__":
    write_tables()
    for j, ct, cp in descent_rows():
        print(f"J {j:+.3f}  C_T {ct:.4f}  C_P {cp:.4f}")
