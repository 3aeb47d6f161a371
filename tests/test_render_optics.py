"""Reflection, refraction and Fresnel terms against their textbook formulas."""

import math

import numpy as np
import pytest
import taichi as ti

from render import optics
from sim import backend


def test_normal_incidence_matches_r0():
    for ratio in (optics.ENTER_RATIO, optics.LEAVE_RATIO, 1.0 / 1.5):
        r0 = ((1.0 - ratio) / (1.0 + ratio)) ** 2
        assert optics.schlick_np(1.0, ratio) == pytest.approx(r0, rel=1e-12)
        assert optics.fresnel_exact_np(1.0, ratio) == pytest.approx(r0, rel=1e-9)
    assert optics.fresnel_exact_np(1.0, 0.75) == pytest.approx(0.0204, abs=1e-4)  # water, ~2 %


def test_grazing_incidence_reflects_everything():
    assert optics.schlick_np(0.0, optics.ENTER_RATIO) == pytest.approx(1.0)
    assert optics.fresnel_exact_np(1e-6, optics.ENTER_RATIO) == pytest.approx(1.0, abs=1e-4)


def test_exact_fresnel_is_the_mean_of_s_and_p():
    # Independent form: Rs, Rp from Snell's law for unpolarised light.
    for ratio in (optics.ENTER_RATIO, optics.LEAVE_RATIO):
        for deg in (0.0, 10.0, 30.0, 45.0, 48.0, 60.0, 80.0):
            ci = math.cos(math.radians(deg))
            st2 = ratio * ratio * (1.0 - ci * ci)
            if st2 >= 1.0:
                continue
            ct = math.sqrt(1.0 - st2)
            n1, n2 = 1.0, 1.0 / ratio
            rs = ((n1 * ci - n2 * ct) / (n1 * ci + n2 * ct)) ** 2
            rp = ((n1 * ct - n2 * ci) / (n1 * ct + n2 * ci)) ** 2
            assert optics.fresnel_exact_np(ci, ratio) == pytest.approx(0.5 * (rs + rp), rel=1e-9, abs=1e-12)


def test_total_internal_reflection_beyond_critical_angle():
    crit = math.degrees(math.asin(1.0 / optics.LEAVE_RATIO))
    assert crit == pytest.approx(48.6, abs=0.05)
    for deg in (crit + 0.2, 55.0, 70.0, 89.0):
        assert optics.fresnel_exact_np(math.cos(math.radians(deg)), optics.LEAVE_RATIO) == 1.0
    assert optics.fresnel_exact_np(math.cos(math.radians(crit - 0.5)), optics.LEAVE_RATIO) < 1.0
    n = np.array([0.0, 0.0, 1.0])
    a = math.radians(60.0)
    d = np.array([math.sin(a), 0.0, -math.cos(a)])
    assert optics.refract_np(d, n, optics.LEAVE_RATIO) is None


def test_snell_and_mirror_directions():
    n = np.array([0.0, 1.0, 0.0])
    for deg in (0.0, 20.0, 45.0, 70.0):
        a = math.radians(deg)
        d = np.array([math.sin(a), -math.cos(a), 0.0])
        r = optics.reflect_np(d, n)
        assert np.allclose(r, [math.sin(a), math.cos(a), 0.0])
        t = optics.refract_np(d, n, optics.ENTER_RATIO)
        assert np.linalg.norm(t) == pytest.approx(1.0)
        assert t[0] == pytest.approx(optics.ENTER_RATIO * math.sin(a))  # sin(t) = (n_i/n_t) sin(i)
        assert t[1] < 0.0


@ti.kernel
def _eval(cosines: ti.types.ndarray(dtype=ti.f32, ndim=1), out: ti.types.ndarray(dtype=ti.f32, ndim=2)):
    for i in range(cosines.shape[0]):
        c = cosines[i]
        out[i, 0] = optics.schlick(c, optics.ENTER_RATIO)
        out[i, 1] = optics.fresnel_exact(c, optics.LEAVE_RATIO)
        out[i, 2] = optics.fresnel_exact(c, optics.ENTER_RATIO)
        s = ti.sqrt(1.0 - c * c)
        d = ti.Vector([s, -c, 0.0])
        n = ti.Vector([0.0, 1.0, 0.0])
        t, k = optics.refract(d, n, optics.ENTER_RATIO)
        r = optics.reflect(d, n)
        out[i, 3] = t[0]
        out[i, 4] = k
        out[i, 5] = r[1]


def test_taichi_versions_match_numpy_twins():
    backend.init()
    angles = np.array([0.0, 15.0, 30.0, 45.0, 48.0, 50.0, 65.0, 85.0])
    cos = np.cos(np.radians(angles)).astype(np.float32)
    out = np.zeros((len(cos), 6), np.float32)
    _eval(cos, out)
    for i, c in enumerate(cos.astype(np.float64)):
        assert out[i, 0] == pytest.approx(optics.schlick_np(c, optics.ENTER_RATIO), abs=1e-5)
        assert out[i, 1] == pytest.approx(optics.fresnel_exact_np(c, optics.LEAVE_RATIO), abs=1e-5)
        assert out[i, 2] == pytest.approx(optics.fresnel_exact_np(c, optics.ENTER_RATIO), abs=1e-5)
        assert out[i, 3] == pytest.approx(optics.ENTER_RATIO * math.sqrt(1.0 - c * c), abs=1e-5)
        assert out[i, 4] > 0.0
        assert out[i, 5] == pytest.approx(c, abs=1e-5)
