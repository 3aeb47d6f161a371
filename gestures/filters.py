"""One Euro filter (Casiez, Roussel, Vogel, CHI 2012): a low-pass whose cutoff rises with speed,
so a still hand is steady and a fast one does not lag much."""

from __future__ import annotations

import math

import numpy as np


def _alpha(cutoff: float, dt: float) -> float:
    tau = 1.0 / (2.0 * math.pi * cutoff)
    return 1.0 / (1.0 + tau / dt)


class OneEuroFilter:
    """Filters a scalar or vector signal sampled at irregular times.

    min_cutoff (Hz) sets the smoothing at rest, beta how fast the cutoff grows with speed, and
    d_cutoff (Hz) the smoothing of the speed estimate. `scale` in __call__ divides the speed
    before it meets beta, so beta can be given in unit-free terms (e.g. per palm width).
    """

    def __init__(self, min_cutoff: float = 1.0, beta: float = 0.0, d_cutoff: float = 1.0) -> None:
        if min_cutoff <= 0 or d_cutoff <= 0 or beta < 0:
            raise ValueError("OneEuroFilter: cutoffs must be > 0 and beta >= 0")
        self.min_cutoff, self.beta, self.d_cutoff = min_cutoff, beta, d_cutoff
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None
        self._x: np.ndarray | None = None
        self._dx: np.ndarray | None = None

    def __call__(self, t: float, x, scale: float = 1.0) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        if self._t is None or t <= self._t:
            if self._t is not None and t < self._t:
                raise ValueError(f"OneEuroFilter: time went backwards ({t} < {self._t})")
            if self._x is None:
                self._t, self._x, self._dx = t, x.copy(), np.zeros_like(x)
            return self._x.copy()
        dt = t - self._t
        dx = (x - self._x) / dt
        self._dx = self._dx + _alpha(self.d_cutoff, dt) * (dx - self._dx)
        speed = float(np.linalg.norm(self._dx)) / max(scale, 1e-12)
        cutoff = self.min_cutoff + self.beta * speed
        self._x = self._x + _alpha(cutoff, dt) * (x - self._x)
        self._t = t
        return self._x.copy()
