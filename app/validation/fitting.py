"""A damped cosine fit in pure numpy (variable projection over frequency and decay rate)."""

from __future__ import annotations

import math

import numpy as np


def _linear_part(t: np.ndarray, y: np.ndarray, omega: float, decay: float):
    e = np.exp(-decay * t)
    basis = np.stack([np.ones_like(t), e * np.cos(omega * t), e * np.sin(omega * t)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    res = y - basis @ coef
    return float(res @ res), coef


def fit_damped_cosine(t, y, omega_guess: float | None = None) -> dict:
    """Fit y = c + exp(-decay t) (a cos(omega t) + b sin(omega t)).

    omega_guess (rad/s) centres the search; without it the periodogram peak is used. Returns
    omega, decay (1/s), amplitude sqrt(a^2 + b^2), offset c and the RMS residual.
    """
    t = np.asarray(t, np.float64)
    y = np.asarray(y, np.float64)
    if len(t) < 8:
        raise ValueError("fit_damped_cosine: need at least 8 samples")
    span = t[-1] - t[0]
    t = t - t[0]
    if omega_guess is None:
        omegas = np.linspace(0.5, 40.0, 400) * 2 * math.pi / span
        power = [_linear_part(t, y, w, 0.0)[0] for w in omegas]
        omega_guess = float(omegas[int(np.argmin(power))])
    lo, hi = 0.3 * omega_guess, 3.0 * omega_guess
    dlo, dhi = 0.0, 10.0 / span
    best = None
    for _ in range(6):  # zoom in on the least-squares minimum
        ws = np.linspace(lo, hi, 41)
        ds = np.linspace(dlo, dhi, 21)
        for w in ws:
            for d in ds:
                ss, coef = _linear_part(t, y, float(w), float(d))
                if best is None or ss < best[0]:
                    best = (ss, float(w), float(d), coef)
        _, w0, d0, _ = best
        dw, dd = (hi - lo) / 8, (dhi - dlo) / 8
        lo, hi = max(1e-9, w0 - dw), w0 + dw
        dlo, dhi = max(-2.0 / span, d0 - dd), d0 + dd
    ss, w, d, coef = best
    return {"omega": w, "decay": d, "amplitude": float(math.hypot(coef[1], coef[2])),
            "offset": float(coef[0]), "rms_residual": float(math.sqrt(ss / len(t)))}
