"""SPH smoothing kernels of Mueller, Charypar & Gross 2003 ("Particle-based fluid simulation
for interactive applications"), as used by the paper (section 3).

h is the support radius. Normalisations are computed once per support radius (`Coefficients`),
not per evaluation. The Python twins (`*_np`) serve set-up code and tests.
"""


import math
from dataclasses import dataclass

import numpy as np
import taichi as ti


@dataclass(frozen=True)
class Coefficients:
    """Kernel normalisations for one support radius h."""

    h: float

    @property
    def poly6(self) -> float:  # W = poly6 (h^2 - r^2)^3
        return 315.0 / (64.0 * math.pi * self.h**9)

    @property
    def poly6_grad(self) -> float:  # grad W = poly6_grad (h^2 - r^2)^2 r_vec
        return -6.0 * self.poly6

    @property
    def poly6_lap(self) -> float:  # lap W = poly6_lap (h^2 - r^2) (3 h^2 - 7 r^2)
        return -6.0 * self.poly6

    @property
    def spiky_grad(self) -> float:  # grad W = spiky_grad (h - r)^2 r_vec / r
        return -45.0 / (math.pi * self.h**6)

    @property
    def visc_lap(self) -> float:  # lap W = visc_lap (h - r)
        return 45.0 / (math.pi * self.h**6)


@ti.func
def poly6(r2: ti.f32, h2: ti.f32, c: ti.f32) -> ti.f32:
    w = 0.0
    if r2 < h2:
        d = h2 - r2
        w = c * d * d * d
    return w


@ti.func
def poly6_grad(r: ti.math.vec3, r2: ti.f32, h2: ti.f32, c: ti.f32) -> ti.math.vec3:
    g = ti.math.vec3(0.0)
    if r2 < h2:
        d = h2 - r2
        g = c * d * d * r
    return g


@ti.func
def poly6_lap(r2: ti.f32, h2: ti.f32, c: ti.f32) -> ti.f32:
    w = 0.0
    if r2 < h2:
        w = c * (h2 - r2) * (3.0 * h2 - 7.0 * r2)
    return w


@ti.func
def spiky_grad(r: ti.math.vec3, r2: ti.f32, h: ti.f32, c: ti.f32) -> ti.math.vec3:
    """Zero for r -> 0 too, where the direction is undefined (coincident particles)."""
    g = ti.math.vec3(0.0)
    if r2 < h * h and r2 > 1e-12 * h * h:
        rl = ti.sqrt(r2)
        d = h - rl
        g = (c * d * d / rl) * r
    return g


@ti.func
def visc_lap(r2: ti.f32, h: ti.f32, c: ti.f32) -> ti.f32:
    w = 0.0
    if r2 < h * h:
        w = c * (h - ti.sqrt(r2))
    return w


# of a kernel moment M_i = sum_j V_j (x_j - x_i) grad W_ij^T, below which it is not inverted. Its
# eigenvalues are about 1 in a resting lattice, 0.5 across a flat free surface and 0 across a line
# of spray; with poly6's gradient (the csf normal): 1.06, face 0.53 / 0.84, edge 0.31-0.66,
# corner 0.24-0.51 (so corners keep the plain sum, edges are inverted)
MIN_MOMENT_EIGENVALUE = 0.25


@ti.func
def all_eigenvalues_above(m, lo: ti.f32) -> ti.i32:
    """Whether sym(m) - lo I is positive definite (Sylvester: its leading minors are > 0): the
    eigenvalue test without solving for them. A kernel moment sum_j V_j (x_j - x_i) grad W_ij^T
    is symmetric for a radial kernel but for rounding."""
    s = 0.5 * (m + m.transpose()) - lo * ti.Matrix.identity(ti.f32, 3)
    minor2 = s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
    return s[0, 0] > 0.0 and minor2 > 0.0 and s.determinant() > 0.0


# --- numpy twins for set-up and tests -----------------------------------------------------------


def poly6_np(r: np.ndarray, h: float) -> np.ndarray:
    c = Coefficients(h).poly6
    return np.where(r < h, c * np.clip(h * h - r * r, 0.0, None) ** 3, 0.0)


def spiky_grad_mag_np(r: np.ndarray, h: float) -> np.ndarray:
    """|grad W_spiky| as a function of r (the gradient points along -r_hat)."""
    c = Coefficients(h).spiky_grad
    return np.where(r < h, -c * np.clip(h - r, 0.0, None) ** 2, 0.0)


def visc_lap_np(r: np.ndarray, h: float) -> np.ndarray:
    c = Coefficients(h).visc_lap
    return np.where(r < h, c * np.clip(h - r, 0.0, None), 0.0)


def lattice_density_sum(spacing: float, h: float) -> float:
    """sum_j W_poly6(|x_j|) over a cubic lattice of the given spacing, self term included.

    The particle mass is rest_density / this, so that a particle inside a resting lattice has
    exactly the rest density.
    """
    k = int(math.ceil(h / spacing))
    ax = np.arange(-k, k + 1) * spacing
    x, y, z = np.meshgrid(ax, ax, ax, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    return float(poly6_np(r, h).sum())


def lattice_gradient_factor(spacing: float, h: float) -> float:
    """How much of a linear field's slope the spiky-gradient SPH sum recovers on a resting lattice
    (about 0.95 for h = 2 spacings). Dividing the pressure gradient by it makes the discrete
    operator exact there, so a column at rest carries its weight at the right pressure."""
    k = int(math.ceil(h / spacing))
    ax = np.arange(-k, k + 1) * spacing
    x, y, z = np.meshgrid(ax, ax, ax, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    volume = 1.0 / lattice_density_sum(spacing, h)
    g = spiky_grad_mag_np(r, h) / np.where(r > 0, r, 1.0)
    return float((volume * x * x * np.where(r > 0, g, 0.0)).sum())
