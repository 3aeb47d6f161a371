"""Reflection, refraction and Fresnel terms (paper section 2.4 and 4.2).

Each formula exists twice: a Taichi function used by the ray tracer and a numpy twin that tests
compare it with. Directions are unit vectors; `n` faces the incoming ray (n . d < 0).
"""


import numpy as np
import taichi as ti

N_WATER = 4.0 / 3.0
ENTER_RATIO = 1.0 / N_WATER  # n_i / n_t from air into water (0.75)
LEAVE_RATIO = N_WATER  # n_i / n_t from water into air (1.33)


@ti.func
def reflect(d, n):
    return d - 2.0 * n.dot(d) * n


@ti.func
def refract(d, n, ratio):
    """Snell refraction of d through a surface with normal n (facing d) for ratio = n_i / n_t.

    Returns (t, k); k < 0 means total internal reflection and t is then meaningless."""
    c = -n.dot(d)
    k = 1.0 - ratio * ratio * (1.0 - c * c)
    t = ratio * d + (ratio * c - ti.sqrt(ti.max(k, 0.0))) * n
    return t, k


@ti.func
def schlick(cos_i, ratio):
    r0 = (1.0 - ratio) / (1.0 + ratio)
    r0 = r0 * r0
    m = 1.0 - cos_i
    return r0 + (1.0 - r0) * m * m * m * m * m


@ti.func
def fresnel_exact(cos_i, ratio):
    """Unpolarised Fresnel reflectance (paper eq. 3) for ratio = n_i / n_t; 1 under TIR."""
    eta = 1.0 / ratio  # n_t / n_i
    g2 = eta * eta + cos_i * cos_i - 1.0
    r = 1.0
    if g2 > 0.0:
        g = ti.sqrt(g2)
        a = (g - cos_i) / (g + cos_i)
        b = (cos_i * (g + cos_i) - 1.0) / (cos_i * (g - cos_i) + 1.0)
        r = 0.5 * a * a * (1.0 + b * b)
    return r


# --- numpy twins ---------------------------------------------------------------------------------


def reflect_np(d: np.ndarray, n: np.ndarray) -> np.ndarray:
    return d - 2.0 * np.dot(n, d) * n


def refract_np(d: np.ndarray, n: np.ndarray, ratio: float) -> np.ndarray | None:
    """Refracted direction, or None under total internal reflection."""
    c = -np.dot(n, d)
    k = 1.0 - ratio * ratio * (1.0 - c * c)
    if k < 0.0:
        return None
    return ratio * d + (ratio * c - np.sqrt(k)) * n


def schlick_np(cos_i: float, ratio: float) -> float:
    r0 = ((1.0 - ratio) / (1.0 + ratio)) ** 2
    return r0 + (1.0 - r0) * (1.0 - cos_i) ** 5


def fresnel_exact_np(cos_i: float, ratio: float) -> float:
    """Paper eq. 3 literally: c = cos_i * n_i/n_t, g = sqrt(1 + c^2 - (n_i/n_t)^2)."""
    c = cos_i * ratio
    g2 = 1.0 + c * c - ratio * ratio
    if g2 <= 0.0:
        return 1.0
    g = np.sqrt(g2)
    q = ratio * ratio
    return 0.5 * ((g - c) / (g + c)) ** 2 * (1.0 + ((c * (g + c) - q) / (c * (g - c) + q)) ** 2)
