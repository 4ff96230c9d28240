"""``Quadrotor``: the JSBSim quadrotor behind an SI interface.

This is the JSBSim boundary of ``aero``: feet, slugs, pounds, inches and property names stay in
this file.  ``step()`` is kept cheap (cached property nodes, no allocation) because the twin
calls it at the physics rate in lockstep with MuJoCo; ``state`` is built on demand.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import jsbsim
import numpy as np
from numpy.typing import ArrayLike, NDArray

from aero.config import AeroConfig
from aero.frames import (
    LocalNed,
    Quat,
    euler_to_quat,
    frd_to_structural,
    quat_to_rotmat,
    structural_to_frd,
)

MODEL_ROOT = Path(__file__).resolve().parent / "models"
MODEL_NAME = "phantom3"

# Unit conversions at the boundary (exact definitions: NIST SP 811, appendix B).
FT_M = 0.3048
IN_M = 0.0254
LBF_N = 4.4482216152605
LBFFT_NM = LBF_N * FT_M
SLUG_KG = LBF_N / FT_M  # 1 lbf = 1 slug * 1 ft/s^2
SLUGFT2_KGM2 = SLUG_KG * FT_M**2
LBM_KG = 0.45359237
G0_MPS2 = 9.80665  # standard gravity, also JSBSim's lbm -> lbf factor

# JSBSim turbulence models (FGWinds::tType): ttNone, ..., ttMilspec = 3, ttTustin = 4
_TURB_TYPE = {"none": 0, "milspec": 3, "tustin": 4}
# JSBSim cosine-gust frames (FGWinds::eGustFrame): gfNone, gfBody, gfWind, gfLocal (= NED)
_GUST_FRAME_NED = 3
N_ROTORS = 4
# With host propagation the height goes to JSBSim's atmosphere when it has moved this much: the
# ISA density changes by 1e-6 over it (1.2e-4 per metre near sea level)
_AGL_RESOLUTION_M = 0.01
# With host propagation another engine integrates the rigid body (twin/cosim): JSBSim's
# propagation, its ground contact (the host's floor carries the feet), the external load (the
# legs are in the host's multibody), the gravity-adding accelerations and the I/O are off.
_HOST_OWNED_MODELS = (
    "FGPropagate",
    "FGGroundReactions",
    "FGExternalReactions",
    "FGAccelerations",
    "FGInput",
    "FGOutput",
)


@dataclass(frozen=True)
class QuadState:
    """The vehicle's state in SI units: NED / body FRD, as MAVLink and the bridge expect.

    Position and velocity are those of the CG (airframe and payload together), relative to
    the start point; the specific force is the one an accelerometer at the CG reads.
    """

    time_s: float
    position_ned_m: NDArray[np.float64]
    velocity_ned_mps: NDArray[np.float64]
    q_body_to_ned: tuple[float, float, float, float]
    euler_rad: tuple[float, float, float]  # roll, pitch, yaw (z-y-x)
    rates_frd_radps: NDArray[np.float64]
    specific_force_frd_mps2: NDArray[np.float64]
    rotor_speed_rpm: NDArray[np.float64]
    battery_voltage_v: float
    battery_current_a: float
    battery_power_w: float
    battery_soc: float


@dataclass(frozen=True)
class VehicleParams:
    """Figures of the model that a controller needs, read from the JSBSim files (one source)."""

    mass_kg: float  # airframe + payload
    airframe_mass_kg: float  # the model's empty weight (Mass.xml)
    inertia_kgm2: tuple[float, float, float]
    rotor_xy_frd_m: tuple[tuple[float, float], ...]  # relative to the CG with payload
    rotor_ccw: tuple[bool, ...]  # seen from above
    prop_diameter_m: float
    ct_static: float
    cp_static: float
    motor_ke_vs_per_rad: float
    motor_r_ohm: float
    motor_i0_a: float
    battery_r_ohm: float  # the pack's internal resistance, shared by the four motors
    rho_kgpm3: float

    @property
    def k_thrust(self) -> float:
        """Static thrust per (rad/s)^2: C_T rho D^4 / (2 pi)^2."""
        return self.ct_static * self.rho_kgpm3 * self.prop_diameter_m**4 / (2 * math.pi) ** 2

    @property
    def k_torque(self) -> float:
        """Static drag torque per (rad/s)^2: C_P rho D^5 / (2 pi)^3."""
        return self.cp_static * self.rho_kgpm3 * self.prop_diameter_m**5 / (2 * math.pi) ** 3

    def max_rotor_thrust_n(self, ocv_v: float) -> float:
        """Static thrust of one rotor with all four at full duty on a pack at open-circuit
        voltage ``ocv_v``: the model's ceiling (Motors.xml, Battery.xml).  Per motor
        ``ocv - N r_b i = ke w + r_m i`` with ``i = k_Q w^2 / ke + i0``: the four motors share
        the pack's resistance, so each sees ``r_m + N r_b``."""
        ke, kq = self.motor_ke_vs_per_rad, self.k_torque
        r_eff = self.motor_r_ohm + N_ROTORS * self.battery_r_ohm
        a = r_eff * kq / ke
        c = r_eff * self.motor_i0_a - ocv_v
        if c >= 0.0:  # the pack cannot overcome the no-load current
            return 0.0
        w = (-ke + math.sqrt(ke * ke - 4.0 * a * c)) / (2.0 * a)
        return self.k_thrust * w * w


def _rotor_plane_height_m() -> float:
    """Mean height of the rotor hubs above the structural origin (Propulsion.xml, metres)."""
    path = MODEL_ROOT / "aircraft" / MODEL_NAME / "Propulsion.xml"
    zs = []
    for loc in ET.parse(path).getroot().iter("location"):
        assert loc.get("unit") == "M"
        zs.append(float(loc.findtext("z", "nan")))
    return sum(zs) / len(zs)


class Quadrotor:
    """The JSBSim Phantom 3-class quadrotor, stepped at ``config.physics_rate_hz``.

    Use ``set_esc(duties)`` (or a ``FlightController``) to drive the rotors, ``step()`` to
    advance one physics step, ``state`` to read the vehicle, ``set_external_load`` for the
    legs' force and moment at the attachment point.  ``fdm`` is the underlying
    ``jsbsim.FGFDMExec``, there for benchmarks and debugging, not as an interface.
    """

    def __init__(
        self,
        config: AeroConfig,
        *,
        single_step_integrators: bool = False,
        host_propagation: bool = False,
    ):
        """``single_step_integrators``: integrate with one-step methods (rectangular Euler for
        the rates, trapezoidal for the positions) instead of JSBSim's default Adams-Bashforth
        2/3 for translation.  Multi-step methods extrapolate the force history, which is right
        for smooth aerodynamics and wrong for a load that a co-simulated contact changes from
        one step to the next.

        ``host_propagation``: JSBSim is the airframe's force model only and another engine
        (the twin's MuJoCo) integrates the rigid body; drive it with :meth:`step_at` instead
        of :meth:`step`.  See :meth:`step_at` for how the host's state reaches JSBSim."""
        self.config = config
        self._single_step = single_step_integrators
        self.host_propagation = host_propagation
        self.dt = config.dt_us * 1e-6  # the integer-microsecond step (DESIGN.md, Time)
        jsbsim.FGJSBBase().debug_lvl = 0  # JSBSim prints its banner on stdout otherwise
        fdm = jsbsim.FGFDMExec(str(MODEL_ROOT), None)
        fdm.set_debug_level(0)
        # before load_model: FCS components (the battery's integrator) take their dt at load
        fdm.set_dt(self.dt)
        if not fdm.load_model(MODEL_NAME):
            raise RuntimeError(f"JSBSim could not load {MODEL_ROOT / 'aircraft' / MODEL_NAME}")
        self.fdm = fdm
        self._run = fdm.run
        pm = fdm.get_property_manager()
        node = pm.get_node
        self._esc = [node(f"fcs/esc-cmd-norm[{i}]") for i in range(N_ROTORS)]
        self._rpm = [node(f"propulsion/engine[{i}]/propeller-rpm") for i in range(N_ROTORS)]
        self._lat = node("position/lat-geod-rad")
        self._lon = node("position/long-gc-rad")
        self._h = node("position/h-sl-ft")
        self._vn = node("velocities/v-north-fps")
        self._ve = node("velocities/v-east-fps")
        self._vd = node("velocities/v-down-fps")
        self._phi = node("attitude/phi-rad")
        self._theta = node("attitude/theta-rad")
        self._psi = node("attitude/psi-rad")
        self._p = node("velocities/p-rad_sec")
        self._q = node("velocities/q-rad_sec")
        self._r = node("velocities/r-rad_sec")
        # specific force at the CG: all forces but gravity over the mass (JSBSim's a-pilot
        # reads zero on the first step after a hold-down and adds eyepoint rotation terms)
        self._fbx = node("forces/fbx-total-lbs")
        self._fby = node("forces/fby-total-lbs")
        self._fbz = node("forces/fbz-total-lbs")
        self._vbat = node("quad/battery/voltage-v")
        self._ibat = node("quad/battery/current-a")
        self._pbat = node("quad/battery/power-w")
        self._soc = node("quad/battery/soc")
        self._soc0 = node("quad/battery/soc-initial")
        self._used = node("quad/battery/used-ah")
        self._cap = node("quad/battery/capacity-ah")
        self._time = node("simulation/sim-time-sec")
        self._fx = node("external_reactions/leg_load/x")
        self._fy = node("external_reactions/leg_load/y")
        self._fz = node("external_reactions/leg_load/z")
        self._ml = node("external_reactions/leg_moment/l")
        self._mm = node("external_reactions/leg_moment/m")
        self._mn = node("external_reactions/leg_moment/n")
        self._hold = node("forces/hold-down")
        # everything JSBSim applied last step but gravity, and the external load's part of it
        # (the legs' load is the only external reaction in the model: phantom3.xml)
        self._totals = tuple(
            node(n).get_double_value
            for n in (
                "forces/fbx-total-lbs",
                "forces/fby-total-lbs",
                "forces/fbz-total-lbs",
                "forces/fbx-external-lbs",
                "forces/fby-external-lbs",
                "forces/fbz-external-lbs",
                "moments/l-total-lbsft",
                "moments/m-total-lbsft",
                "moments/n-total-lbsft",
                "moments/l-external-lbsft",
                "moments/m-external-lbsft",
                "moments/n-external-lbsft",
            )
        )
        self._getters = tuple(
            n.get_double_value
            for n in (
                self._lat,
                self._lon,
                self._h,
                self._vn,
                self._ve,
                self._vd,
                self._phi,
                self._theta,
                self._psi,
                self._p,
                self._q,
                self._r,
                self._vbat,
                self._ibat,
            )
        )
        self._esc_setters = tuple(n.set_double_value for n in self._esc)
        self._load_setters = tuple(
            n.set_double_value for n in (self._fx, self._fy, self._fz, self._ml, self._mm, self._mn)
        )
        # host propagation (step_at): the air velocity goes in through the steady wind
        self._wind_setters = tuple(
            node(f"atmosphere/wind-{k}-fps").set_double_value for k in ("north", "east", "down")
        )
        self._total_wind = tuple(
            node(f"atmosphere/total-wind-{k}-fps").get_double_value
            for k in ("north", "east", "down")
        )
        self._set_agl = node("position/h-agl-ft").set_double_value
        self._loads = self._totals[0:3] + self._totals[6:9]
        self._rpm_getters = tuple(n.get_double_value for n in self._rpm)
        self._host_getters = self._rpm_getters + (
            self._vbat.get_double_value,
            self._ibat.get_double_value,
            self._soc.get_double_value,
        )
        self._started = False
        self._rotor_plane_height_m = _rotor_plane_height_m()
        self.reset()

    # -- set-up -----------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the configured start: hovering height, rotors spun up, no external load."""
        c = self.config
        f = self.fdm
        if self._started:
            # clears the FCS states (the battery's charge integrator) that run_ic keeps, and
            # puts declared properties back to their file values: configure after it.  Twice:
            # the first reset's own pass integrates one step of the last flight's current
            # (the FCS runs before the rotors are reset); the second starts from rest, so a
            # reset vehicle is the same, to the bit, as a new one
            self.set_esc((0.0,) * N_ROTORS)
            f.reset_to_initial_conditions(0)
            f.reset_to_initial_conditions(0)
        self._started = True
        f["simulation/randomseed"] = c.seed
        f["ic/lat-geod-deg"] = c.start.latitude_deg
        f["ic/long-gc-deg"] = c.start.longitude_deg
        f["ic/terrain-elevation-ft"] = c.start.ground_elevation_m / FT_M
        f["ic/h-agl-ft"] = c.start.height_m / FT_M
        # host propagation: JSBSim's own state stays level, heading north, at rest (see
        # step_at); the host's attitude and velocity reach the force models as airspeed
        host = self.host_propagation
        f["ic/psi-true-deg"] = 0.0 if host else c.start.yaw_deg
        f["ic/phi-deg"] = 0.0 if host else c.start.roll_deg
        f["ic/theta-deg"] = 0.0 if host else c.start.pitch_deg
        for name in ("u-fps", "v-fps", "w-fps", "p-rad_sec", "q-rad_sec", "r-rad_sec"):
            f["ic/" + name] = 0.0
        self._set_payload()
        if self._single_step:
            # FGPropagate's eIntegrateType: 1 rectangular Euler, 2 trapezoidal
            for what, kind in (("rate", 1), ("position", 2)):
                for axis in ("rotational", "translational"):
                    f[f"simulation/integrator/{what}/{axis}"] = kind
        # rotor drag acts in the rotor plane (Aero.xml); its height from Propulsion.xml
        f["quad/aero/rotor-plane-height-ft"] = self._rotor_plane_height_m / FT_M
        f["quad/battery/soc-initial"] = c.battery.initial_soc
        f["external_reactions/leg_load/magnitude"] = 1.0
        f["external_reactions/leg_moment/magnitude-lbsft"] = 1.0
        sx, sy, sz = frd_to_structural(c.payload.attachment_frd_m) / IN_M
        f["external_reactions/leg_load/location-x-in"] = sx
        f["external_reactions/leg_load/location-y-in"] = sy
        f["external_reactions/leg_load/location-z-in"] = sz
        self.set_external_load((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        if not f.run_ic():
            raise RuntimeError("JSBSim initial conditions failed")
        self._set_wind()  # after run_ic, which clears the atmosphere's wind
        self._agl_m = c.start.height_m
        for model in _HOST_OWNED_MODELS:
            # JSBSim 1.3's switches for hosts that own the propagation (FGFDMExec::Run skips a
            # disabled model): the host integrates the body, its ground and the legs' load
            f[f"simulation/models/{model}/enabled"] = 0.0 if host else 1.0
        self.origin = LocalNed(
            self._lat.get_double_value(),
            self._lon.get_double_value(),
            self._h.get_double_value() * FT_M,
        )
        self._to_ned = self.origin.to_ned
        self.params = self._read_params()
        self._lbf_to_mps2 = LBF_N / self.params.mass_kg
        self._t0 = 0.0
        self._spin_up()
        self._t0 = self._time.get_double_value()

    def _set_payload(self) -> None:
        p = self.config.payload
        f = self.fdm
        # payload.point_mass false: the legs' weight comes back through the external load
        f["inertia/pointmass-weight-lbs[0]"] = (p.mass_kg if p.point_mass else 0.0) / LBM_KG
        sx, sy, sz = frd_to_structural(p.position_frd_m) / IN_M
        f["inertia/pointmass-location-X-inches[0]"] = sx
        f["inertia/pointmass-location-Y-inches[0]"] = sy
        f["inertia/pointmass-location-Z-inches[0]"] = sz

    def _set_wind(self) -> None:
        w = self.config.wind
        f = self.fdm
        # the air the host's body moves through (step_at): the configured steady wind, and
        # JSBSim's gust and turbulence of the last step (none yet)
        self._air_steady_ned_fps = tuple(v / FT_M for v in w.steady_ned_mps)
        self._air_extra_ned_fps = (0.0, 0.0, 0.0)
        self._wind_set_ned_fps = self._air_steady_ned_fps
        self._still_air = w.turbulence.kind == "none" and not any(w.steady_ned_mps)
        n, e, d = w.steady_ned_mps
        f["atmosphere/wind-north-fps"] = n / FT_M
        f["atmosphere/wind-east-fps"] = e / FT_M
        f["atmosphere/wind-down-fps"] = d / FT_M
        f["atmosphere/turb-type"] = _TURB_TYPE[w.turbulence.kind]
        f["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = (
            w.turbulence.wind_at_6m_mps / FT_M
        )
        f["atmosphere/turbulence/milspec/severity"] = w.turbulence.severity

    def _spin_up(self) -> None:
        """Spin the rotors up to hover speed with the vehicle held in place (``hold-down``),
        so that a run starts in steady hover instead of falling for the motors' lag."""
        steps = round(self.config.start.spin_up_s / self.dt)
        if steps == 0:
            return
        duty = self.hover_duty()
        self.hold_down(True)
        self.set_esc((duty,) * N_ROTORS)
        for _ in range(steps):
            self.fdm.run()
        self.hold_down(False)
        # the spin-up (stall currents of tens of amps) is preparation, not flight: the run
        # starts with the configured state of charge
        f = self.fdm
        f["quad/battery/soc-initial"] = (
            self.config.battery.initial_soc
            + f["quad/battery/used-ah"] / f["quad/battery/capacity-ah"]
        )

    @staticmethod
    @functools.cache
    def _xml(path: Path) -> ET.Element:
        """A model file's tree, parsed once per process (every reset reads the rotors' and
        the propeller's: a training env resets a vehicle every episode).  Read only."""
        return ET.parse(path).getroot()

    def _read_params(self) -> VehicleParams:
        f = self.fdm
        acdir = MODEL_ROOT / "aircraft" / MODEL_NAME
        cg_m = np.array([f["inertia/cg-x-in"], f["inertia/cg-y-in"], f["inertia/cg-z-in"]]) * IN_M
        self._cg_frd_m = structural_to_frd(cg_m)
        self._attach_from_cg_frd_m = (
            np.asarray(self.config.payload.attachment_frd_m, dtype=float) - self._cg_frd_m
        )
        rotors_xy, ccw = [], []
        for i, eng in enumerate(self._xml(acdir / "Propulsion.xml").iter("engine")):
            loc = eng.find("thruster/location")
            assert loc is not None and loc.get("unit") == "M"
            xyz = np.array([float(loc.findtext(k, "nan")) for k in ("x", "y", "z")])
            x, y, _ = structural_to_frd(xyz - cg_m)  # relative to the CG with payload
            rotors_xy.append((float(x), float(y)))
            # JSBSim's sense +1 turns clockwise seen from behind the thrust axis, which points
            # up here: so clockwise seen from below, counter-clockwise seen from above.
            ccw.append(f[f"propulsion/engine[{i}]/propeller-sense"] > 0)
        prop = self._xml(MODEL_ROOT / "engine" / "DJI_9450.xml")
        diameter_in = float(prop.findtext("diameter", "nan"))

        def static_coeff(name: str) -> float:
            # the row at J = 0 (the tables run on below it, into descent: aero/descent.py)
            for table in prop.iter("table"):
                if table.get("name") == name:
                    rows = (table.findtext("tableData") or "").split()
                    js, cs = [float(x) for x in rows[0::2]], [float(x) for x in rows[1::2]]
                    return float(np.interp(0.0, js, cs))
            raise ValueError(f"DJI_9450.xml has no table {name}")

        return VehicleParams(
            mass_kg=f["inertia/mass-slugs"] * SLUG_KG,
            airframe_mass_kg=f["inertia/empty-weight-lbs"] * LBM_KG,
            inertia_kgm2=(
                f["inertia/ixx-slugs_ft2"] * SLUGFT2_KGM2,
                f["inertia/iyy-slugs_ft2"] * SLUGFT2_KGM2,
                f["inertia/izz-slugs_ft2"] * SLUGFT2_KGM2,
            ),
            rotor_xy_frd_m=tuple(rotors_xy),
            rotor_ccw=tuple(ccw),
            prop_diameter_m=diameter_in * IN_M,
            ct_static=static_coeff("C_THRUST"),
            cp_static=static_coeff("C_POWER"),
            motor_ke_vs_per_rad=f["quad/motor/ke-v_s_per_rad"],
            motor_r_ohm=f["quad/motor/r-ohm"],
            motor_i0_a=f["quad/motor/i0-a"],
            battery_r_ohm=f["quad/battery/r-internal-ohm"],
            rho_kgpm3=f["atmosphere/rho-slugs_ft3"] * SLUG_KG / FT_M**3,
        )

    # -- the static propulsion model, for controllers and for the hover check ----------------
    def duty_for_thrust(self, thrust_n: float, voltage_v: float | None = None) -> float:
        """ESC duty that holds one rotor at ``thrust_n`` in still air (steady state)."""
        p = self.params
        v = self._vbat.get_double_value() if voltage_v is None else voltage_v
        omega = math.sqrt(max(thrust_n, 0.0) / p.k_thrust)
        current = p.k_torque * omega * omega / p.motor_ke_vs_per_rad + p.motor_i0_a
        return (p.motor_ke_vs_per_rad * omega + p.motor_r_ohm * current) / v

    def hover_duty(self) -> float:
        """Duty for hover at the configured mass, with the battery's sag at that load."""
        p = self.params
        thrust = p.mass_kg * G0_MPS2 / N_ROTORS
        ocv = self.battery_ocv_v()
        r_b = self.battery_resistance_ohm()
        v = ocv
        # fixed point: the pack current depends on the voltage it sags to; the sag is ~5% of
        # the voltage, so each pass shrinks the error ~20x and 20 passes are exact
        for _ in range(20):
            d = self.duty_for_thrust(thrust, v)
            omega = math.sqrt(thrust / p.k_thrust)
            i_motor = (d * v - p.motor_ke_vs_per_rad * omega) / p.motor_r_ohm
            v = ocv - r_b * N_ROTORS * d * i_motor
        return self.duty_for_thrust(thrust, v)

    def battery_soc(self) -> float:
        """State of charge: Battery.xml's formula on the latest charge integral (its soc output
        lags one step, which matters right after the spin-up resets it)."""
        return (
            self._soc0.get_double_value()
            - self._used.get_double_value() / self._cap.get_double_value()
        )

    def battery_resistance_ohm(self) -> float:
        """Internal resistance of the pack (Battery.xml)."""
        return self.fdm["quad/battery/r-internal-ohm"]

    def battery_energy_wh(self) -> float:
        """Energy of a full pack to empty at the open-circuit voltage (Battery.xml: capacity
        times the mean of its linear OCV, 4 x (3.3 + 4.35) / 2 V)."""
        f = self.fdm
        v0, v1 = f["quad/battery/v-empty-per-cell"], f["quad/battery/v-full-per-cell"]
        return f["quad/battery/capacity-ah"] * f["quad/battery/cells"] * 0.5 * (v0 + v1)

    def battery_cells(self) -> int:
        """Cells in series in the pack (Battery.xml)."""
        return int(self.fdm["quad/battery/cells"])

    def battery_ocv_v(self) -> float:
        """Open-circuit voltage of the pack at its present state of charge (Battery.xml)."""
        f = self.fdm
        v0, v1 = f["quad/battery/v-empty-per-cell"], f["quad/battery/v-full-per-cell"]
        return f["quad/battery/cells"] * (v0 + (v1 - v0) * self.battery_soc())

    # -- the hot path -----------------------------------------------------------------------
    def set_esc(self, duties: ArrayLike) -> None:
        """ESC commands in [0, 1] for rotors 0..3 (front right, rear left, front left, rear
        right); the ESC clips them."""
        s0, s1, s2, s3 = self._esc_setters
        d0, d1, d2, d3 = duties  # type: ignore[misc]
        s0(float(d0))
        s1(float(d1))
        s2(float(d2))
        s3(float(d3))

    def set_external_load(self, force_frd_n: ArrayLike, moment_frd_nm: ArrayLike) -> None:
        """Force (N) and moment (N m) in body FRD, acting at the configured attachment point;
        held until the next call."""
        fx, fy, fz = force_frd_n  # type: ignore[misc]
        mx, my, mz = moment_frd_nm  # type: ignore[misc]
        # JSBSim's BODY frame for external reactions is x forward, y right, z down (the body
        # axes; only the location is structural).  With magnitude 1 the un-normalised
        # direction is the load itself.
        sx, sy, sz, sl, sm, sn = self._load_setters
        sx(float(fx) / LBF_N)
        sy(float(fy) / LBF_N)
        sz(float(fz) / LBF_N)
        sl(float(mx) / LBFFT_NM)
        sm(float(my) / LBFFT_NM)
        sn(float(mz) / LBFFT_NM)

    def hold_down(self, held: bool) -> None:
        """Clamp the vehicle in place (a thrust stand); forces are still computed."""
        self._hold.set_double_value(1.0 if held else 0.0)

    def step(self) -> None:
        """Advance one physics step (1 / physics_rate_hz)."""
        self._run()

    def step_with_load(self, force_frd_n: ArrayLike, moment_frd_nm: ArrayLike) -> None:
        """Advance one step with this external load acting over it.

        JSBSim integrates first and computes forces after (FGFDMExec runs FGPropagate before the
        force models), so a load set before :meth:`step` acts only from the step after.  For a
        load that another engine computed from the present state, as the coupled twin's legs,
        that is a step of delay in a stiff loop; here the forces and accelerations are computed
        again with the new load and integration suspended (dt = 0), then the step is taken."""
        self.set_external_load(force_frd_n, moment_frd_nm)
        f = self.fdm
        f.suspend_integration()
        self._run()
        f.resume_integration()
        self._run()

    def step_at(
        self,
        vel_body_frd_mps: tuple[float, float, float],
        q_body_to_ned: tuple[float, float, float, float],
        height_agl_m: float,
    ) -> None:
        """One physics step of the force models (motors, rotors, battery, drag, wind) at the
        host's state: the CG's velocity over the ground in body axes, the attitude and the
        CG's height above the ground (``host_propagation`` only).  Then :meth:`loads_frd`
        holds the forces for the step.

        JSBSim 1.3's Python binding has no setter for the propagated velocity or attitude
        (``velocities/*`` and ``attitude/*`` are read-only; only the position is writable).
        Its force models see the body's motion through one quantity, the air velocity in
        body axes (``velocities/*-aero-fps``, FGAuxiliary: ``vUVW - Tl2b * total wind``), so
        JSBSim's own state is held level, heading north and at rest (``Tl2b = I``,
        ``vUVW = 0``) and the steady-wind property carries the motion: written as
        ``-(v_body - R^T W) - extra``, with ``W`` the air's velocity (configured steady wind
        plus JSBSim's gust and turbulence, ``extra``, of the last step), it makes the air
        velocity JSBSim computes the one of the host's state.  The height goes to
        ``position/h-agl-ft`` (the atmosphere).  Left out, because FGPropeller takes the
        body rates from JSBSim's held state (and the rates, like the turbulence's rotation,
        are read-only properties): the rotors' gyroscopic moment and each rotor's inflow from
        the body rates (FGPropeller's ``AeroPQR x r``, a rate damping).  Measured against
        JSBSim's own propagation in a manoeuvre to 25 deg and 4.5 rad/s
        (tests/aero/test_host_propagation.py): thrust within 0.37 %, moments within 18 mN m,
        where the pitch authority is 1.9 N m."""
        u, v, w = vel_body_frd_mps
        u, v, w = u / FT_M, v / FT_M, w / FT_M
        if not self._still_air:
            en, ee, ed = self._air_extra_ned_fps
            sn, se, sd = self._air_steady_ned_fps
            an, ae, ad = sn + en, se + ee, sd + ed
            # the air's velocity in body axes: R^T W, R the body-to-NED rotation of q
            qw, qx, qy, qz = q_body_to_ned
            u -= (
                (1 - 2 * (qy * qy + qz * qz)) * an
                + 2 * (qx * qy + qw * qz) * ae
                + 2 * (qx * qz - qw * qy) * ad
            )
            v -= (
                2 * (qx * qy - qw * qz) * an
                + (1 - 2 * (qx * qx + qz * qz)) * ae
                + 2 * (qy * qz + qw * qx) * ad
            )
            w -= (
                2 * (qx * qz + qw * qy) * an
                + 2 * (qy * qz - qw * qx) * ae
                + (1 - 2 * (qx * qx + qy * qy)) * ad
            )
            u, v, w = u + en, v + ee, w + ed  # JSBSim adds its gust and turbulence again
        s_n, s_e, s_d = self._wind_setters
        s_n(-u)
        s_e(-v)
        s_d(-w)
        if abs(height_agl_m - self._agl_m) > _AGL_RESOLUTION_M:
            # JSBSim's altitude setter recomputes its location (a sixth of a step's cost)
            self._agl_m = height_agl_m
            self._set_agl(height_agl_m / FT_M)
        self._run()
        if not self._still_air:
            tn, te, td = (g() for g in self._total_wind)
            self._air_extra_ned_fps = (tn + u, te + v, td + w)

    def loads_frd(self) -> tuple[float, float, float, float, float, float]:
        """Force (N) and moment about the airframe's CG (N m), body FRD, that the force models
        gave in the last step, gravity apart: rotors, drag, and with ``host_propagation``
        nothing else (the legs and the ground are the host's)."""
        gfx, gfy, gfz, gl, gm, gn = self._loads
        return (
            gfx() * LBF_N,
            gfy() * LBF_N,
            gfz() * LBF_N,
            gl() * LBFFT_NM,
            gm() * LBFFT_NM,
            gn() * LBFFT_NM,
        )

    def host_readings(self) -> tuple[float, ...]:
        """Rotor speeds (rpm x4), battery voltage (V), current (A) and state of charge as
        JSBSim last computed them: what a host records each step."""
        r0, r1, r2, r3, v, a, soc = self._host_getters
        return r0(), r1(), r2(), r3(), v(), a(), soc()

    def rotor_rpm(self) -> tuple[float, float, float, float]:
        g0, g1, g2, g3 = self._rpm_getters
        return g0(), g1(), g2(), g3()

    # -- readings ---------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time since the end of the spin-up (the start of the run), s."""
        return self._time.get_double_value() - self._t0

    def fast_readings(self) -> tuple[float, ...]:
        """What a controller reads every step, as plain floats (no allocation beyond the
        tuple): north, east, down (m), v_n, v_e, v_d (m/s), roll, pitch, yaw (rad),
        p, q, r (rad/s), battery voltage (V) and current (A), as a flight controller reads
        them (PX4's battery_status carries both)."""
        # bound methods looked up once, called without a loop: this runs every physics step
        glat, glon, gh, gvn, gve, gvd, gphi, gtheta, gpsi, gp, gq, gr, gvb, gib = self._getters
        n, e, d = self._to_ned(glat(), glon(), gh() * FT_M)
        return (
            n,
            e,
            d,
            gvn() * FT_M,
            gve() * FT_M,
            gvd() * FT_M,
            gphi(),
            gtheta(),
            gpsi(),
            gp(),
            gq(),
            gr(),
            gvb(),
            gib(),
        )

    @property
    def state(self) -> QuadState:
        r = self.fast_readings()
        return QuadState(
            time_s=self.time_s,
            position_ned_m=np.array(r[0:3]),
            velocity_ned_mps=np.array(r[3:6]),
            q_body_to_ned=euler_to_quat(r[6], r[7], r[8]),
            euler_rad=(r[6], r[7], r[8]),
            rates_frd_radps=np.array(r[9:12]),
            specific_force_frd_mps2=np.array(
                [
                    n.get_double_value() * self._lbf_to_mps2
                    for n in (self._fbx, self._fby, self._fbz)
                ]
            ),
            rotor_speed_rpm=self.rotor_speed_rpm(),
            battery_voltage_v=r[12],
            battery_current_a=r[13],
            battery_power_w=self.battery_power_w(),
            battery_soc=self.battery_soc(),
        )

    def attachment_state(self) -> tuple[NDArray[np.float64], NDArray[np.float64], Quat]:
        """Position (m) and velocity (m/s) in NED of the attachment point, and the body
        attitude: the pose the twin drives the legs' base to."""
        return self.attachment_from_readings(self.fast_readings())

    def attachment_from_readings(
        self, r: tuple[float, ...]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], Quat]:
        """:meth:`attachment_state` from readings already taken (``fast_readings``), for the
        twin's physics-rate loop, which reads the vehicle once per step."""
        q = euler_to_quat(r[6], r[7], r[8])
        rot = quat_to_rotmat(q)
        r_body = self._attach_from_cg_frd_m
        w = r[9:12]
        w_x_r = (
            w[1] * r_body[2] - w[2] * r_body[1],
            w[2] * r_body[0] - w[0] * r_body[2],
            w[0] * r_body[1] - w[1] * r_body[0],
        )
        pos = np.array(r[0:3]) + rot @ r_body
        vel = np.array(r[3:6]) + rot @ np.array(w_x_r)
        return pos, vel, q

    def own_loads_frd(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Force (N) and moment about the CG (N m), body FRD, that JSBSim applied to the
        airframe in the last step apart from gravity and the external load: rotors, drag,
        ground.  The coupled twin gives them to its MuJoCo replica of the airframe."""
        fx, fy, fz, ex, ey, ez, ml, mm, mn, el, em, en = (g() for g in self._totals)
        return (
            ((fx - ex) * LBF_N, (fy - ey) * LBF_N, (fz - ez) * LBF_N),
            ((ml - el) * LBFFT_NM, (mm - em) * LBFFT_NM, (mn - en) * LBFFT_NM),
        )

    @property
    def attachment_from_cg_frd_m(self) -> tuple[float, float, float]:
        """The legs' attachment point relative to the CG (body FRD, m)."""
        x, y, z = self._attach_from_cg_frd_m
        return float(x), float(y), float(z)

    def rotor_hubs_frd_m(self) -> tuple[tuple[float, float, float], ...]:
        """Rotor hub positions in body FRD relative to the CG (for drawing the vehicle)."""
        z = -self._rotor_plane_height_m - self._cg_frd_m[2]
        return tuple((x, y, float(z)) for x, y in self.params.rotor_xy_frd_m)

    def rotor_speed_rpm(self) -> NDArray[np.float64]:
        return np.array([n.get_double_value() for n in self._rpm])

    def battery_power_w(self) -> float:
        """Power drawn from the battery (W)."""
        return self._pbat.get_double_value()

    def rotor_thrust_n(self) -> NDArray[np.float64]:
        """Thrust of each rotor (N), as JSBSim's propeller computes it."""
        f = self.fdm
        return np.array([f[f"propulsion/engine[{i}]/thrust-lbs"] * LBF_N for i in range(4)])

    def start_gust(
        self, velocity_ned_mps: ArrayLike, rise_s: float, hold_s: float, fall_s: float
    ) -> None:
        """A 1-cosine gust (JSBSim's cosine gust) in NED: ramps up over ``rise_s``, holds,
        ramps down over ``fall_s``."""
        v = np.asarray(velocity_ned_mps, dtype=float)
        mag = float(np.linalg.norm(v))
        if mag == 0.0:
            return
        f = self.fdm
        f["atmosphere/cosine-gust/frame"] = _GUST_FRAME_NED
        f["atmosphere/cosine-gust/X-velocity-ft_sec"] = v[0] / mag
        f["atmosphere/cosine-gust/Y-velocity-ft_sec"] = v[1] / mag
        f["atmosphere/cosine-gust/Z-velocity-ft_sec"] = v[2] / mag
        f["atmosphere/cosine-gust/magnitude-ft_sec"] = mag / FT_M
        f["atmosphere/cosine-gust/startup-duration-sec"] = rise_s
        f["atmosphere/cosine-gust/steady-duration-sec"] = hold_s
        f["atmosphere/cosine-gust/end-duration-sec"] = fall_s
        f["atmosphere/cosine-gust/start"] = 1
        self._still_air = False

    def air_velocity_ned_mps(self) -> NDArray[np.float64]:
        """Total wind (steady + gust + turbulence) in NED, m/s."""
        f = self.fdm
        return np.array(
            [f[f"atmosphere/total-wind-{k}-fps"] * FT_M for k in ("north", "east", "down")]
        )
