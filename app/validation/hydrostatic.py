"""Hydrostatic column: p(y) against rho0 g (H - y) after settling (validation.md 2.4).

A square column (H = 0.5 m, width 0.2 m) in a box, with c = 10 sqrt(g H) (density excess 1 % at
the bottom) and Monaghan's artificial viscosity (alpha 0.2) against the ringing, settles for
60 H / c. It starts as water at rest does, squeezed by its weight (sim/seeding.py: the lattice
compressed layer by layer, the carried density hydrostatic), so what is measured is whether the
walls and the pressure force hold that state. Particle pressures and heights averaged over the
last third are compared with the line; H is the fill height (the
weight over the base fixes the bottom pressure whatever the compression). The error is the RMS
deviation over all particles divided by rho0 g H; a line fit gives the slope against -rho0 g,
and the profile's error (each layer's mean pressure against the line) is reported beside it.
A settled column is at rest: the rms speed left at the end and the walls' net work over the run
(physics.energy_budget) are reported too.
"""

from __future__ import annotations

import math

import numpy as np

from app.validation.common import G, row, run_scene

NAME = "hydrostatic"
H = 0.5
W = 0.2
RHO = 1000.0
C = 10.0 * math.sqrt(G * H)
LEVELS = (15, 20, 30)  # H / spacing
ALPHA = 0.2
SETTLE = 60.0  # in units of H / c
TAIL = 1.0 / 3.0


def scene(level: int, variant: str) -> dict:
    s = H / level
    return {
        "physics": {"pressure": variant, "stiffness": C * C, "artificial_viscosity": ALPHA,
                    "gravity": [0.0, -G, 0.0]},
        "fluid": {"spacing": s, "box": [{"min": [-W / 2, 0.0, -W / 2], "max": [W / 2, H, W / 2]}]},
        "container": {"type": "box", "position": [0.0, 0.6 * H, 0.0], "size": [W, 1.2 * H, W],
                      "friction": 0.0},
        "world": {"min": [-W, -0.05, -W], "max": [W, 1.3 * H, W]},
    }


def hydrostatic_error(y: np.ndarray, p: np.ndarray, rho: float, g: float, height: float,
                      layer: float) -> dict:
    """RMS of p - rho g (height - y) over rho g height, the same for the layers' means (layers one
    `layer` thick from the lowest particle), a line fit p = a + b y, and the mean
    pressure of the bottom layer (y within layer/2 of the lowest particle) over its reference."""
    y = np.asarray(y, np.float64)
    p = np.asarray(p, np.float64)
    ref = rho * g * (height - y)
    scale = rho * g * height
    b, a = np.polyfit(y, p, 1)
    mid = (y > 0.25 * height) & (y < 0.75 * height)
    b_mid = np.polyfit(y[mid], p[mid], 1)[0] if mid.sum() > 2 else float("nan")
    bottom = y < y.min() + 0.5 * layer
    bins = np.round((y - y.min()) / layer).astype(int)
    profile = np.array([np.mean((p - ref)[bins == k]) for k in np.unique(bins)])
    return {
        "rel_l2": float(np.sqrt(np.mean((p - ref) ** 2)) / scale),
        # the profile p(y): each layer's mean pressure against the line (the particle scatter
        # within a layer, frozen into a settled disordered packing, left out)
        "profile_rel_l2": float(np.sqrt(np.mean(profile**2)) / scale),
        "slope_ratio": float(-b / (rho * g)),
        "slope_ratio_bulk": float(-b_mid / (rho * g)),  # middle half: away from floor and surface
        "surface_from_fit": float(-a / b) if b != 0 else None,
        "bottom_ratio": float(np.mean(p[bottom]) / np.mean(ref[bottom])),
    }


def run(level: int, variant: str) -> dict:
    sc = scene(level, variant)
    sc["physics"]["energy_budget"] = True  # what the walls put in, beside the profile
    s = sc["fluid"]["spacing"]
    t_end = SETTLE * H / C
    acc = {"y": None, "p": None, "k": 0}

    def probe(state):
        if state.time >= (1 - TAIL) * t_end - 1e-9:
            y = state.positions[:, 1].astype(np.float64)
            p = state.pressures.astype(np.float64)
            if acc["k"] == 0:
                acc["y"], acc["p"] = y.copy(), p.copy()
            else:
                acc["y"] += y
                acc["p"] += p
            acc["k"] += 1
        v2 = (state.velocities.astype(np.float64) ** 2).sum(1)
        return {"t": state.time, "top": float(np.percentile(state.positions[:, 1], 99.0)),
                "rho_max": float(state.densities.max() / RHO), "rms_speed": float(np.sqrt(v2.mean()))}

    r = run_scene(sc, t_end, t_end / 150, probe)
    if r.failed or acc["k"] == 0:
        return row(NAME, variant, r, None, "rel_l2_pressure")
    y = acc["y"] / acc["k"]
    p = acc["p"] / acc["k"]
    e = hydrostatic_error(y, p, RHO, G, H, s)
    top0, top1 = r.samples[0]["top"], r.samples[-1]["top"]
    return row(NAME, variant, r, e["rel_l2"], "rel_l2_pressure", **e,
               surface_drift_spacings=(top1 - top0) / s,
               density_excess_bottom_theory=G * H / C**2, averaged_samples=acc["k"],
               # a settled column is at rest: what is left moving, and the walls' net work on it
               rms_speed_end=r.samples[-1]["rms_speed"], work_j=r.work_j,
               wall_work_j=r.work_j.get("StatePressure.particle"))
