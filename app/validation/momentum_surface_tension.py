"""Momentum with surface tension on: the momentum case's spinning, flying drop with sigma =
0.0728 N/m (the default surface-tension model, or the variant's). Surface tension is an internal
force, so linear momentum and the angular momentum about the centre of mass should keep their
start values; the error is the larger of the two relative drifts (largest over the run), each
also recorded on its own (drift_P, drift_L).
"""

from __future__ import annotations

from app.validation import momentum
from app.validation.drop_oscillation import SIGMA

NAME = "momentum_surface_tension"
LEVELS = momentum.LEVELS


def scene(level: int, variant: str) -> dict:
    return momentum.scene(level, variant, SIGMA)


def run(level: int, variant: str) -> dict:
    return momentum.run(level, variant, sigma=SIGMA, name=NAME)
