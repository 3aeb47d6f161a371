"""Laplace pressure of a static drop: p_in against 2 sigma / R (validation.md 2.3).

A sphere of water in zero gravity, heavily damped (Lamb time a quarter of the l = 2 period), is
left to settle for one period; over the last 40 % the mean pressure of the inner particles
(r < R/2) against the ambient 0 is compared with 2 sigma / R. (Inner minus the outer shell, as
before, hid a spurious compression that the shell carries too.) The outer shell's pressure and
the largest speed left (the spurious currents) are recorded. A second figure is the force
balance across the drop's three mid-planes: the pressure force sum p_i V_i w(d_i) (V_i = m / rho_i,
w a hat of one spacing's half width, so that it integrates to 1 across the plane) against the
pull of the surface on the rim, 2 pi R sigma; its error |F / (2 pi R sigma) - 1| is
`error_force_balance`. It counts the surface layer's pressure too, which p_in leaves out.
"""

from __future__ import annotations

import math

import numpy as np

from app.validation import drop_oscillation
from app.validation.common import centroid, equivalent_radius, row, run_scene
from app.validation.drop_oscillation import RHO, SIGMA, rayleigh_omega

NAME = "laplace_pressure"
R = 0.01
LEVELS = (6, 8, 10, 14)  # R / spacing
PERIOD = 2 * math.pi / rayleigh_omega(SIGMA, RHO, R)
MU = RHO * R**2 / (5.0 * 0.25 * PERIOD)
SETTLE = 1.0  # periods
TAIL = 0.4  # fraction of the run averaged


def scene(level: int, variant: str) -> dict:
    return drop_oscillation.scene(level, variant, mu=MU)


def inner_outer_pressure(x: np.ndarray, p: np.ndarray, radius: float, spacing: float) -> tuple[float, float]:
    """Mean pressure of the particles within radius/2 of the centroid, and of the outer shell."""
    r = np.linalg.norm(np.asarray(x, np.float64) - centroid(x), axis=1)
    inner = r < 0.5 * radius
    outer = r > radius - spacing
    if not inner.any() or not outer.any():
        raise ValueError("inner_outer_pressure: the drop has no inner or no outer particles")
    return float(np.mean(p[inner])), float(np.mean(p[outer]))


def midplane_force(x: np.ndarray, p: np.ndarray, rho: np.ndarray, spacing: float, rho0: float = RHO) -> float:
    """Pressure force across the planes through the centroid normal to x, y and z (mean of the
    three): sum of p_i V_i w(d_i), V_i = rho0 spacing^3 / rho_i, w(d) = max(0, 1 - |d|/s) / s."""
    x = np.asarray(x, np.float64)
    d = x - centroid(x)
    vol = rho0 * spacing**3 / np.asarray(rho, np.float64)
    pv = np.asarray(p, np.float64) * vol
    w = np.clip(1.0 - np.abs(d) / spacing, 0.0, None) / spacing  # (N, 3): one column per plane
    return float((pv @ w).mean())


def run(level: int, variant: str) -> dict:
    sc = scene(level, variant)
    s = sc["fluid"]["spacing"]

    def probe(state):
        r_eff = equivalent_radius(len(state.positions), s)
        p_in, p_out = inner_outer_pressure(state.positions, state.pressures, r_eff, s)
        speed = float(np.sqrt((state.velocities.astype(np.float64) ** 2).sum(1).max()))
        force = midplane_force(state.positions, state.pressures, state.densities, s)
        return {"t": state.time, "p_in": p_in, "p_out": p_out, "vmax": speed, "radius": r_eff, "force": force}

    t_end = SETTLE * PERIOD
    r = run_scene(sc, t_end, t_end / 100, probe)
    if r.failed:
        return row(NAME, variant, r, None, "rel_err_laplace_dp")
    tail = [q for q in r.samples if q["t"] >= (1 - TAIL) * t_end - 1e-12]
    p_in = float(np.mean([q["p_in"] for q in tail]))
    p_out = float(np.mean([q["p_out"] for q in tail]))
    radius = tail[-1]["radius"]
    dp_theory = 2 * SIGMA / radius
    dp = p_in  # against the ambient pressure 0
    vmax = float(max(q["vmax"] for q in tail))
    force_ratio = float(np.mean([q["force"] for q in tail])) / (2 * math.pi * radius * SIGMA)
    return row(NAME, variant, r, abs(dp / dp_theory - 1.0), "rel_err_laplace_dp", dp=dp, dp_theory=dp_theory,
               dp_ratio=dp / dp_theory, p_in=p_in, p_out=p_out, shell_dp_ratio=(p_in - p_out) / dp_theory,
               radius=radius, force_balance_ratio=force_ratio, error_force_balance=abs(force_ratio - 1.0),
               spurious_speed_max=vmax, spurious_capillary_number=vmax * MU / SIGMA)
