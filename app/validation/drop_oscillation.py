"""Drop oscillation: the l = 2 mode of a free drop against Rayleigh and Lamb (validation.md 2.2).

A sphere of water (R about 1 cm, zero gravity) first settles for half a period under heavy
damping (the Laplace-pressure set-up: a lattice sphere is not in equilibrium, and its start-up
currents would swamp the mode), then starts again from there with the velocity field of the
axisymmetric l = 2 mode, v = U (-x, 2y, -z) / R, which is divergence free. The axis ratio
sqrt(<dy^2>/<dx^2>) then oscillates at omega_2 = sqrt(8 sigma / (rho R^3)) and decays at Lamb's
rate 5 nu / R^2 (viscosity is set so that 1/rate is about three periods). R is the radius of the
sphere holding the particles' volume.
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
STIFFNESS = 4.0  # c = 2 m/s: the Laplace pressure compresses the drop by 0.4 %
LEVELS = (6, 8, 10)  # R / spacing
AMPLITUDE = 0.1  # pole displacement / R
PERIODS = 2.2
SETTLE = 0.5  # periods of heavily damped settling first


def rayleigh_omega(sigma: float, rho: float, radius: float, l: int = 2) -> float:
    return math.sqrt(l * (l - 1) * (l + 2) * sigma / (rho * radius**3))


def lamb_decay_rate(nu: float, radius: float, l: int = 2) -> float:
    """1 / tau_l = (l - 1)(2l + 1) nu / R^2."""
    return (l - 1) * (2 * l + 1) * nu / radius**2


OMEGA_NOMINAL = rayleigh_omega(SIGMA, RHO, R)
MU = RHO * R**2 / (5.0 * 3.0 * 2 * math.pi / OMEGA_NOMINAL)  # Lamb time = 3 periods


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


def analyse(t: np.ndarray, ratio: np.ndarray, omega_theory: float, decay_theory: float) -> dict:
    fit = fit_damped_cosine(t, ratio, omega_theory)
    return {
        "omega": fit["omega"],
        "omega_theory": omega_theory,
        "omega_ratio": fit["omega"] / omega_theory,
        "rel_err_omega": abs(fit["omega"] / omega_theory - 1.0),
        "decay": fit["decay"],
        "decay_theory": decay_theory,
        "decay_ratio": fit["decay"] / decay_theory if decay_theory > 0 else None,
        "fit_amplitude": fit["amplitude"],
        "fit_rms_residual": fit["rms_residual"],
    }


def settled(level: int, variant: str) -> tuple[np.ndarray, float]:
    """Positions of the drop after SETTLE periods with the Laplace case's damping, and the
    seconds spent advancing."""
    import sim
    from app.validation import laplace_pressure

    fluid = sim.build(with_overrides(laplace_pressure.scene(level, variant)))
    frames = 25
    t0 = time.perf_counter()
    for _ in range(frames):
        fluid.advance(SETTLE * 2 * math.pi / OMEGA_NOMINAL / frames)
    return fluid.state().positions, time.perf_counter() - t0


def run(level: int, variant: str) -> dict:
    sc = scene(level, variant)
    s = sc["fluid"]["spacing"]
    info = {}
    x_settled, settle_s = settled(level, variant)

    def setup(fluid):
        x = x_settled
        r_eff = equivalent_radius(len(x), s)
        w = rayleigh_omega(SIGMA, RHO, r_eff)
        info.update(radius=r_eff, omega=w)
        fluid.set_particles(x, l2_velocity(x, w, r_eff, AMPLITUDE))

    def probe(state):
        return {"t": state.time, "ratio": axis_ratio_y(state.positions)}

    t_end = PERIODS * 2 * math.pi / OMEGA_NOMINAL
    r = run_scene(sc, t_end, t_end / 120, probe, setup=setup)
    r.wall_s += settle_s
    t = np.array([q["t"] for q in r.samples])
    y = np.array([q["ratio"] for q in r.samples])
    decay_theory = lamb_decay_rate(MU / RHO, info["radius"])
    if r.failed or len(t) < 20:
        return row(NAME, variant, r, None, "rel_err_omega_l2", radius=info["radius"], settle_s=settle_s)
    a = analyse(t, y, info["omega"], decay_theory)
    return row(NAME, variant, r, a["rel_err_omega"], "rel_err_omega_l2", radius=info["radius"], **a,
               settle_s=round(settle_s, 3),
               series={"t": thin(t.round(6).tolist()), "ratio": thin(y.round(5).tolist())})
