"""Drop oscillation: the l = 2 mode of a free drop against Rayleigh and Lamb (validation.md 2.2).

A sphere of water (R about 1 cm, zero gravity, stiffness K = 25 m^2/s^2 so that the Laplace
pressure 2 sigma / R is resolved by the equation of state) first settles for half a period
under heavy damping (the Laplace-pressure set-up: a lattice sphere is not in equilibrium, and
its start-up currents would swamp the mode), then starts again from there with the velocity
field of the axisymmetric l = 2 mode, v = U (-x, 2y, -z) / R (divergence free), pole
displacement 3 % of R. The axis ratio sqrt(<dy^2>/<dx^2>) then oscillates at
omega_2 = sqrt(8 sigma / (rho R^3)) and decays at Lamb's rate 5 nu / R^2 (viscosity set so that
1/rate is five periods); the run lasts five periods. The frequency comes from the zero crossings
of the detrended ratio (with a hysteresis band against noise): at least 6 crossings and half
periods within 25 % of their median, or the run is reported as failed. A damped-cosine fit
gives the decay rate for information. R is the radius of the sphere holding the particles'
volume. The surface-tension force's net work over the run, against the mode's initial kinetic
energy, is reported beside it (physics.energy_budget): a force that is the gradient of a surface
energy does none over whole periods, while viscosity takes energy out.
"""

from __future__ import annotations

import math
import time

import numpy as np

from app.validation.common import axis_ratio_y, equivalent_radius, row, run_scene, thin, with_overrides
from app.validation.fitting import fit_damped_cosine

NAME = "drop_oscillation"
R = 0.01
SIGMA = 0.0728
RHO = 1000.0
STIFFNESS = 25.0  # c = 5 m/s (K >= 25: 2 sigma / R is resolved, compression 0.06 %)
LEVELS = (6, 8, 10, 14)  # R / spacing
AMPLITUDE = 0.03  # pole displacement / R
PERIODS = 5.0
SETTLE = 0.5  # periods of heavily damped settling first
LAMB_PERIODS = 5.0  # Lamb decay time in periods
MIN_CROSSINGS = 6  # zero crossings the frequency needs (5 half periods)
MAX_IRREGULARITY = 0.25  # largest |half period - median| / median accepted
BAND = 0.15  # hysteresis band, fraction of the ratio's 95th-percentile deviation


def rayleigh_omega(sigma: float, rho: float, radius: float, l: int = 2) -> float:
    return math.sqrt(l * (l - 1) * (l + 2) * sigma / (rho * radius**3))


def lamb_decay_rate(nu: float, radius: float, l: int = 2) -> float:
    """1 / tau_l = (l - 1)(2l + 1) nu / R^2."""
    return (l - 1) * (2 * l + 1) * nu / radius**2


OMEGA_NOMINAL = rayleigh_omega(SIGMA, RHO, R)
MU = RHO * R**2 / (5.0 * LAMB_PERIODS * 2 * math.pi / OMEGA_NOMINAL)


def scene(level: int, variant: str, mu: float = MU) -> dict:
    """A sphere of water of radius R in zero gravity, R / level spacing, viscosity mu."""
    s = R / level
    return {
        "physics": {"pressure": variant, "stiffness": STIFFNESS, "surface_tension": SIGMA,
                    "viscosity": mu, "gravity": [0.0, 0.0, 0.0]},
        "fluid": {"spacing": s, "sphere": [{"center": [0.0, 0.0, 0.0], "radius": R}]},
        "container": {"type": "none"},
        "world": {"min": [-3 * R] * 3, "max": [3 * R] * 3},
    }


def l2_velocity(x: np.ndarray, omega: float, radius: float, amplitude: float) -> np.ndarray:
    """Velocities of the l = 2 mode with pole displacement amplitude*R at angular frequency omega."""
    d = np.asarray(x, np.float64) - np.asarray(x, np.float64).mean(axis=0)
    u = 0.5 * amplitude * omega  # v_pole = 2 U = amplitude R omega
    return (u * d * np.array([-1.0, 2.0, -1.0])).astype(np.float32)


def zero_crossings(t: np.ndarray, y: np.ndarray, band: float) -> np.ndarray:
    """Times where y changes sign, counted only once y has gone beyond +-band on the new side
    (noise near zero makes no extra crossings); linear interpolation at the last sign change."""
    t, y = np.asarray(t, np.float64), np.asarray(y, np.float64)
    side, last, out = 0, 0, []
    for k, v in enumerate(y):
        s = 1 if v > band else -1 if v < -band else 0
        if s == 0:
            continue
        if side and s != side:
            j = max(i for i in range(last, k) if (y[i] > 0) != (y[i + 1] > 0))
            out.append(t[j] + y[j] * (t[j + 1] - t[j]) / (y[j] - y[j + 1]))
        side, last = s, k
    return np.array(out)


def crossing_frequency(t, y, baseline: float | None = None, min_crossings: int = MIN_CROSSINGS,
                       max_irregularity: float = MAX_IRREGULARITY, band: float = BAND) -> dict:
    """Angular frequency from the crossings of y through baseline (without one: through its linear
    trend, which a decaying oscillation biases), with its gate.

    omega = pi / (slope of crossing time against crossing number). Returns {"ok", "reason",
    "omega", "crossings", "half_periods", "irregularity"}; ok is False (omega None) with fewer
    than min_crossings crossings or a half period off the median by more than max_irregularity.
    """
    t, y = np.asarray(t, np.float64), np.asarray(y, np.float64)
    d = y - (baseline if baseline is not None else np.polyval(np.polyfit(t, y, 1), t))
    c = zero_crossings(t, d, band * float(np.percentile(np.abs(d), 95)))
    hp = np.diff(c)
    out = {"ok": False, "reason": None, "omega": None, "crossings": len(c),
           "half_periods": hp.tolist(), "irregularity": None}
    if len(c) < min_crossings:
        out["reason"] = f"{len(c)} zero crossings, {min_crossings} needed"
        return out
    med = float(np.median(hp))
    out["irregularity"] = irr = float(np.abs(hp - med).max() / med)
    if irr > max_irregularity:
        out["reason"] = (f"irregular half periods (largest off the median by {irr:.0%}, "
                         f"{max_irregularity:.0%} allowed)")
        return out
    half = float(np.polyfit(np.arange(len(c)), c, 1)[0])
    out.update(ok=True, omega=math.pi / half)
    return out


def analyse(t: np.ndarray, ratio: np.ndarray, omega_theory: float, decay_theory: float) -> dict:
    """The zero-crossing frequency against theory (None when its gate fails, with the reason),
    and a damped-cosine fit's decay rate for information; the fit's offset is the crossings'
    baseline."""
    try:
        fit = fit_damped_cosine(t, ratio, omega_theory)
    except ValueError:
        fit = None
    zc = crossing_frequency(t, ratio, fit["offset"] if fit else None)
    out = {"omega": zc["omega"], "omega_theory": omega_theory, "crossings": zc["crossings"],
           "half_period_irregularity": zc["irregularity"], "reason": zc["reason"],
           "omega_ratio": None, "rel_err_omega": None}
    if zc["ok"]:
        ratio_w = zc["omega"] / omega_theory
        out.update(omega_ratio=ratio_w, rel_err_omega=abs(ratio_w - 1.0))
    if fit is None:
        return out
    out.update(decay=fit["decay"], decay_theory=decay_theory,
               decay_ratio=fit["decay"] / decay_theory if decay_theory > 0 else None,
               omega_fit=fit["omega"], fit_amplitude=fit["amplitude"], fit_rms_residual=fit["rms_residual"])
    return out


def energy_figures(r, kinetic0: float) -> dict:
    """The force terms' work over the run against the mode's initial kinetic energy: a
    surface-tension force that is the gradient of an energy does none net over whole periods."""
    st = sum(w for k, w in r.work_j.items() if "SurfaceTension." in k)
    return {"work_j": r.work_j, "kinetic0_j": kinetic0,
            "surface_tension_work_over_kinetic0": st / kinetic0 if kinetic0 > 0 else None}


def settled(level: int, variant: str) -> tuple[np.ndarray, np.ndarray, float]:
    """Positions and densities of the drop after SETTLE periods with the Laplace case's damping
    (a continuity density carries the settled pressure on), and the seconds spent advancing."""
    import sim
    from app.validation import laplace_pressure

    fluid = sim.build(with_overrides(laplace_pressure.scene(level, variant)))
    frames = 25
    t0 = time.perf_counter()
    for _ in range(frames):
        fluid.advance(SETTLE * 2 * math.pi / OMEGA_NOMINAL / frames)
    st = fluid.state()
    return st.positions, st.densities, time.perf_counter() - t0


def run(level: int, variant: str) -> dict:
    sc = scene(level, variant)
    sc["physics"]["energy_budget"] = True  # the surface tension's net work, beside the frequency
    s = sc["fluid"]["spacing"]
    info = {}
    x_settled, rho_settled, settle_s = settled(level, variant)

    def setup(fluid):
        x = x_settled
        r_eff = equivalent_radius(len(x), s)
        w = rayleigh_omega(SIGMA, RHO, r_eff)
        info.update(radius=r_eff, omega=w)
        v = l2_velocity(x, w, r_eff, AMPLITUDE)
        info["kinetic0"] = 0.5 * fluid.mass * float((v.astype(np.float64) ** 2).sum())
        fluid.set_particles(x, v, rho_settled)

    def probe(state):
        return {"t": state.time, "ratio": axis_ratio_y(state.positions)}

    t_end = PERIODS * 2 * math.pi / OMEGA_NOMINAL
    r = run_scene(sc, t_end, t_end / (60 * PERIODS), probe, setup=setup)
    r.wall_s += settle_s
    t = np.array([q["t"] for q in r.samples])
    y = np.array([q["ratio"] for q in r.samples])
    decay_theory = lamb_decay_rate(MU / RHO, info["radius"])
    if r.failed or len(t) < 20:
        return row(NAME, variant, r, None, "rel_err_omega_l2", reason=r.failed or f"only {len(t)} samples",
                   radius=info["radius"], settle_s=settle_s)
    a = analyse(t, y, info["omega"], decay_theory)
    reason = a.pop("reason")
    return row(NAME, variant, r, a["rel_err_omega"], "rel_err_omega_l2", reason=reason,
               radius=info["radius"], **a, settle_s=round(settle_s, 3), **energy_figures(r, info["kinetic0"]),
               series={"t": thin(t.round(6).tolist()), "ratio": thin(y.round(5).tolist())})
