"""Dam break against Martin & Moyce (1952), column n^2 = 2 (reference/validation.md 2.1, table a).

A column of width a and height 2a (depth 0.7a) collapses along a tank of length 5a. The surge
front Z = x/a (x from the back wall, largest x in the bottom band y < 1.5 spacings, as in the
peer measurements) is compared with the table against T = t sqrt(2g/a). The error is the raw
RMS of dZ. Beside it, the RMS with the simulated clock delayed by one fixed gate-lift time,
T = 0.175 (the experiment's gate took time to lift; the value is lethe's dam-break example's
time correction), the same for every run and the peer; no shift is fitted per run.
"""

from __future__ import annotations

import math

import numpy as np

from app.validation.common import G, row, run_scene, thin

NAME = "dam_break"
A = 0.5  # column width (m), as in the peer runs
N2 = 2.0
DEPTH = 0.35
LENGTH = 5.0 * A
TANK_H = 3.0 * A
LEVELS = (8, 12, 20, 30)  # particles across the column width
PEER_LEVEL = 20  # the full run's SPlisHSPlasH comparison (the quick run's: LEVELS[0])
STIFFNESS = 1000.0  # c = 31.6 m/s, the peer's WCSPH k = 1e6 (p = k (rho/rho0 - 1))
XSPH = 0.1
T_END = 3.6  # in units of sqrt(a / 2g); covers the table (to T = 3.33)
GATE_SHIFT = 0.175  # T units: the gate's lift time, fixed for all runs
FRAME = 0.005

MM_T = np.array([0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33])
MM_Z = np.array([1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11])


def time_scale(a: float = A) -> float:
    """Seconds per unit of T = t sqrt(2g/a)."""
    return math.sqrt(a / (2.0 * G))


def scene(level: int, variant: str) -> dict:
    s = A / level
    return {
        "physics": {"pressure": variant, "stiffness": STIFFNESS, "xsph": XSPH, "gravity": [0.0, -G, 0.0]},
        "fluid": {"spacing": s, "box": [{"min": [0.0, 0.0, -DEPTH / 2], "max": [A, N2 * A, DEPTH / 2]}]},
        # free-slip walls: the default friction removes 10 % of the tangential velocity per contact
        "container": {"type": "box", "position": [LENGTH / 2, TANK_H / 2, 0.0],
                      "size": [LENGTH, TANK_H, DEPTH], "friction": 0.0},
        "world": {"min": [-0.05, -0.05, -DEPTH / 2 - 0.05],
                  "max": [LENGTH + 0.05, TANK_H + 0.05, DEPTH / 2 + 0.05]},
    }


def front(x: np.ndarray, spacing: float, x_wall: float = 0.0, y_floor: float = 0.0, a: float = A) -> float:
    """Surge front Z = (largest x in the bottom band - back wall) / a."""
    x = np.asarray(x)
    band = x[:, 1] < y_floor + 1.5 * spacing
    xs = x[band, 0] if band.any() else x[:, 0]
    return float((xs.max() - x_wall) / a)


def _dz(T: np.ndarray, Z: np.ndarray, shift: float) -> np.ndarray | None:
    """Z_sim - Z_mm at the table's points, the simulation read at T - shift; None if the run
    covers fewer than 8 of them."""
    tq = MM_T - shift
    ok = (tq >= T[0]) & (tq <= T[-1])
    if ok.sum() < 8:
        return None
    return np.interp(tq[ok], T, Z) - MM_Z[ok]


def mm_errors(T: np.ndarray, Z: np.ndarray, shift: float = GATE_SHIFT) -> dict:
    """RMS of Z_sim - Z_mm at the table's T, raw and with the fixed clock shift (shift > 0
    delays the simulation). Only table points inside the simulated range count; at least 8."""
    T, Z = np.asarray(T, np.float64), np.asarray(Z, np.float64)
    raw = _dz(T, Z, 0.0)
    if raw is None:
        raise ValueError("mm_errors: the run covers fewer than 8 of the table's points")
    dz_s = _dz(T, Z, shift)
    out = {
        "rms_raw": float(np.sqrt(np.mean(raw**2))),
        "max_raw": float(np.abs(raw).max()),
        "mean_raw": float(raw.mean()),
        "points_raw": int(len(raw)),
        "shift": float(shift),
        "rms_shifted": None, "max_shifted": None, "points_shifted": 0,
    }
    if dz_s is not None:
        out.update(rms_shifted=float(np.sqrt(np.mean(dz_s**2))), max_shifted=float(np.abs(dz_s).max()),
                   points_shifted=int(len(dz_s)))
    return out


def run(level: int, variant: str) -> dict:
    sc = scene(level, variant)
    s = sc["fluid"]["spacing"]
    ts = time_scale()

    def probe(state):
        return {"T": state.time / ts, "Z": front(state.positions, s)}

    r = run_scene(sc, T_END * ts, FRAME, probe)
    T = np.array([q["T"] for q in r.samples])
    Z = np.array([q["Z"] for q in r.samples])
    try:
        e = mm_errors(T, Z)
    except ValueError as exc:
        return row(NAME, variant, r, None, "rms_front_Z", reason=str(exc))
    return row(NAME, variant, r, e["rms_raw"], "rms_front_Z", **e,
               series={"T": thin(T.round(4).tolist()), "Z": thin(Z.round(4).tolist())})
