"""The validation's analysis functions on synthetic data (pure numpy, no Taichi)."""

import math

import numpy as np
import pytest

from app.validation import (
    common,
    cube_to_sphere,
    dam_break,
    drop_oscillation,
    hydrostatic,
    laplace_pressure,
    momentum,
    stability,
)
from app.validation.fitting import fit_damped_cosine


def test_mm_errors_headline_is_raw_and_the_shift_is_the_fixed_gate_time():
    T = np.linspace(0.0, 3.6, 400)
    # a run ahead of the experiment by exactly the gate's lift time
    Z = np.interp(T + dam_break.GATE_SHIFT, dam_break.MM_T, dam_break.MM_Z)
    e = dam_break.mm_errors(T, Z)
    assert e["shift"] == dam_break.GATE_SHIFT
    assert e["rms_shifted"] < 0.01
    assert e["rms_raw"] > 0.1 and e["mean_raw"] > 0  # ahead
    # a run 0.3 ahead gets the same fixed shift, not its own: part of its lead stays
    e3 = dam_break.mm_errors(T, np.interp(T + 0.3, dam_break.MM_T, dam_break.MM_Z))
    assert e3["shift"] == dam_break.GATE_SHIFT
    assert e["rms_raw"] < e3["rms_raw"] and 0.05 < e3["rms_shifted"] < e3["rms_raw"]


def test_mm_errors_exact_run_has_zero_raw_error():
    T = np.union1d(np.linspace(0.0, 3.6, 400), dam_break.MM_T)
    Z = np.interp(T, dam_break.MM_T, dam_break.MM_Z)
    e = dam_break.mm_errors(T, Z)
    assert e["rms_raw"] < 1e-9 and e["rms_shifted"] > 0.05
    assert e["points_raw"] == len(dam_break.MM_T)


def test_mm_errors_refuses_a_short_run():
    T = np.linspace(0.0, 1.0, 50)
    with pytest.raises(ValueError):
        dam_break.mm_errors(T, np.ones_like(T))


def test_front_uses_the_bottom_band():
    s = 0.05
    x = np.array([[0.2, 0.01, 0.0], [0.7, 0.02, 0.0], [1.5, 0.5, 0.0]])  # the high one is a splash
    assert dam_break.front(x, s, a=0.5) == pytest.approx(1.4)


def test_damped_cosine_fit_recovers_frequency_and_decay():
    t = np.linspace(0.0, 0.6, 150)
    rng = np.random.default_rng(0)
    y = 1.0 + 0.12 * np.exp(-2.0 * t) * np.cos(24.0 * t + 0.4) + rng.normal(0, 0.002, t.shape)
    f = fit_damped_cosine(t, y, omega_guess=20.0)
    assert f["omega"] == pytest.approx(24.0, rel=0.01)
    assert f["decay"] == pytest.approx(2.0, abs=0.3)
    assert f["amplitude"] == pytest.approx(0.12, rel=0.05)
    f2 = fit_damped_cosine(t, y)  # periodogram start
    assert f2["omega"] == pytest.approx(24.0, rel=0.01)


def test_rayleigh_and_lamb_match_the_reference_table():
    assert drop_oscillation.rayleigh_omega(0.0728, 1000.0, 0.01) == pytest.approx(24.13, abs=0.01)
    assert drop_oscillation.rayleigh_omega(0.0728, 1000.0, 0.001) == pytest.approx(763.2, abs=0.1)
    assert 1.0 / drop_oscillation.lamb_decay_rate(1e-6, 0.01) == pytest.approx(20.0)


def test_l2_velocity_is_divergence_free_with_the_asked_pole_speed():
    x = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    v = drop_oscillation.l2_velocity(x, omega=10.0, radius=1.0, amplitude=0.1)
    assert v[0, 1] == pytest.approx(1.0)  # pole: amplitude * R * omega
    assert v[2, 0] == pytest.approx(-0.5)
    # the velocity gradient, fitted to the field at scattered points: its trace is the divergence
    pts = np.random.default_rng(3).uniform(-1.0, 1.0, (200, 3)) + 5.0
    vel = drop_oscillation.l2_velocity(pts, omega=10.0, radius=1.0, amplitude=0.1).astype(np.float64)
    design = np.hstack([pts, np.ones((len(pts), 1))])
    grad = np.linalg.lstsq(design, vel, rcond=None)[0][:3].T  # grad[i, j] = d v_i / d x_j
    assert np.abs(grad).max() > 0.4  # a real, non-zero strain
    assert abs(np.trace(grad)) < 1e-5
    assert grad[1, 1] == pytest.approx(-2.0 * grad[0, 0], rel=1e-4)  # axisymmetric about y


def _damped(t, omega, amp=0.03, decay=1.0, phase=0.0):
    return 1.0 + amp * np.exp(-decay * t) * np.sin(omega * t + phase)


def test_zero_crossing_frequency_of_a_damped_oscillation():
    w = 24.0
    t = np.linspace(0.0, 5 * 2 * math.pi / w, 300)
    y = _damped(t, w, decay=w / (10 * math.pi))
    zc = drop_oscillation.crossing_frequency(t, y, baseline=1.0)
    assert zc["ok"] and zc["reason"] is None
    assert zc["omega"] == pytest.approx(w, rel=1e-3)
    assert zc["crossings"] == 9 and zc["irregularity"] < 0.01
    trend = drop_oscillation.crossing_frequency(t, y)  # no baseline: the linear trend, biased
    assert trend["ok"] and trend["omega"] == pytest.approx(w, rel=0.01)
    a = drop_oscillation.analyse(t, y, 25.0, 0.7)  # the fit's offset as the baseline
    assert a["omega"] == pytest.approx(w, rel=1e-3) and a["rel_err_omega"] == pytest.approx(0.04, abs=1e-3)
    assert a["half_period_irregularity"] < 0.01
    assert a["decay_ratio"] == pytest.approx(w / (7 * math.pi), rel=0.05)


def test_zero_crossings_ignore_noise_inside_the_band():
    w = 24.0
    t = np.linspace(0.0, 5 * 2 * math.pi / w, 600)
    noisy = _damped(t, w) + np.random.default_rng(1).normal(0.0, 0.002, t.shape)
    raw = np.count_nonzero(np.diff(np.sign(noisy - noisy.mean())))
    zc = drop_oscillation.crossing_frequency(t, noisy)
    assert raw > zc["crossings"]  # chatter near zero, not counted
    assert zc["ok"] and zc["omega"] == pytest.approx(w, rel=0.02)


def test_zero_crossing_gate_refuses_too_few_crossings_and_irregular_half_periods():
    w = 24.0
    t = np.linspace(0.0, 2 * math.pi / w * 1.2, 100)  # 1.2 periods: 2 crossings
    few = drop_oscillation.crossing_frequency(t, _damped(t, w))
    assert not few["ok"] and few["omega"] is None and "crossings" in few["reason"]
    t = np.linspace(0.0, 5 * 2 * math.pi / w, 400)
    chirp = 1.0 + 0.03 * np.sin(w * t * (1.0 + 0.6 * t / t[-1]))  # frequency rises by 60 %
    irr = drop_oscillation.crossing_frequency(t, chirp)
    assert not irr["ok"] and irr["omega"] is None and "irregular" in irr["reason"]


def test_drop_analysis_with_a_failed_gate_gives_a_failed_row():
    t = np.linspace(0.0, 0.1, 60)
    a = drop_oscillation.analyse(t, 1.0 + 0.01 * t, 24.0, 1.0)  # no oscillation at all
    assert a["rel_err_omega"] is None and a["reason"]
    r = common.row("drop_oscillation", "accurate", common.SimRun(particles=10), a["rel_err_omega"], "e",
                   reason=a["reason"])
    assert r["error"] is None and r["status"] == "failed" and r["reason"] == a["reason"]
    ok = common.row("x", "accurate", common.SimRun(particles=10), 0.1, "e")
    assert ok["status"] == "ok" and ok["error"] == 0.1 and "reason" not in ok
    stopped = common.row("x", "accurate", common.SimRun(particles=10, failed="blew up"), 0.1, "e")
    assert stopped["error"] is None and stopped["reason"] == "blew up"


def test_convergence_order_over_the_finest_three_levels():
    from app.validation import convergence

    h = np.array([0.004, 0.002, 0.001, 0.0005])
    err = [10.0] + list(3.0 * h[1:] ** 2)  # the coarsest level is off the line and left out
    assert convergence.order(h, err) == pytest.approx(2.0)
    assert convergence.order(h[::-1], err[::-1]) == pytest.approx(2.0)  # any order of rows
    assert convergence.order(h[1:], [0.1, 0.1, 0.1]) == pytest.approx(0.0, abs=1e-12)
    assert convergence.order(h[1:], [0.1, 0.2, 0.4]) == pytest.approx(-1.0)  # diverging
    assert convergence.order(h, [1.0, 1.0, None, 1.0]) is None  # a failed run among the finest
    assert convergence.order(h[:2], [1.0, 0.5]) is None  # too few levels
    rows = [{"case": "c", "variant": "accurate", "spacing": s, "error": float(e)}
            for s, e in zip(h, err, strict=True)]
    rows.append({"case": "c", "variant": "general", "spacing": 0.001, "error": 0.1})
    out = convergence.orders(rows)
    assert [(o["case"], o["variant"]) for o in out] == [("c", "accurate"), ("c", "general")]
    assert out[0]["order"] == pytest.approx(2.0) and out[0]["spacings"] == sorted(h[1:])
    assert out[1]["order"] is None
    assert convergence.lookup(out, "c", "accurate") == out[0]["order"]


def _lattice_ball(n=12):
    g = np.arange(-n, n + 1, dtype=np.float64)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return x[np.linalg.norm(x, axis=1) <= n]


def test_shape_measures():
    ball = _lattice_ball()
    assert common.axis_ratio_y(ball) == pytest.approx(1.0, abs=1e-9)
    stretched = ball * np.array([1.0, 1.2, 1.0])
    assert common.axis_ratio_y(stretched) == pytest.approx(1.2, rel=1e-6)
    assert common.axis_ratio_y(ball * np.array([1.0, 0.8, 1.0])) < 1.0
    assert common.principal_axis_ratio(stretched) == pytest.approx(1.2, rel=1e-6)
    g = np.arange(10, dtype=np.float64)
    cube = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    assert common.cube_extent_ratio(cube) == pytest.approx(math.sqrt(3))
    assert common.principal_axis_ratio(cube) == pytest.approx(1.0)  # why the extent ratio is needed
    assert abs(common.cube_extent_ratio(ball) - 1.0) < 0.05


def test_cube_body_leaves_out_thrown_particles():
    g = (np.arange(10, dtype=np.float64) - 4.5) * 0.1
    cube = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    stray = np.vstack([cube, [[5.0, 0.0, 0.0]]])
    kept = cube_to_sphere.body(stray, side=1.0)
    assert len(kept) == len(cube)
    assert common.cube_extent_ratio(kept) == pytest.approx(math.sqrt(3))


def test_thrown_off_particles_fail_the_cube():
    g = (np.arange(10, dtype=np.float64) - 4.5) * 0.1
    cube = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    assert cube_to_sphere.thrown_off(cube, side=1.0) == 0
    corner_far = 0.5 * math.sqrt(3.0) * 1.5
    strays = np.vstack([cube, [[corner_far + 0.01, 0.0, 0.0], [0.0, -(corner_far + 0.2), 0.0],
                               [0.0, 0.0, corner_far - 0.05]]])  # the last one still belongs
    assert cube_to_sphere.thrown_off(strays, side=1.0) == 2
    assert cube_to_sphere.shape_error(0.02, 0) == (0.02, None)
    err, why = cube_to_sphere.shape_error(0.02, 2)
    assert err is None and why == "2 particles thrown off"


def test_settle_time_interpolates():
    t = np.array([0.0, 1.0, 2.0])
    r = np.array([1.7, 1.3, 1.0])
    assert cube_to_sphere.settle_time(t, r, 1.1) == pytest.approx(1.0 + 2.0 / 3.0)
    assert cube_to_sphere.settle_time(t, r, 0.9) is None


def test_equivalent_radius():
    assert common.equivalent_radius(1000, 0.1) == pytest.approx((3.0 / (4.0 * math.pi)) ** (1 / 3))


def test_inner_outer_pressure():
    ball = _lattice_ball(10)
    r = np.linalg.norm(ball, axis=1)
    p = np.where(r < 5, 100.0, np.where(r > 9, 10.0, 50.0))
    p_in, p_out = laplace_pressure.inner_outer_pressure(ball + 3.0, p, 10.0, 1.0)
    assert p_in == pytest.approx(100.0)
    assert p_out == pytest.approx(10.0)


def test_midplane_force_of_a_uniform_pressure_ball():
    ball = _lattice_ball(14) * 0.001  # R = 14 spacings of 1 mm
    p = np.full(len(ball), 50.0)
    rho = np.full(len(ball), 1000.0)
    f = laplace_pressure.midplane_force(ball + 0.3, p, rho, 0.001)
    radius = common.equivalent_radius(len(ball), 0.001)
    assert f == pytest.approx(50.0 * math.pi * radius**2, rel=0.02)
    assert laplace_pressure.midplane_force(ball, p, 2 * rho, 0.001) == pytest.approx(f / 2)


def test_hydrostatic_error_of_exact_and_steep_columns():
    y = np.repeat(np.arange(20) * 0.025 + 0.0125, 5)
    exact = 1000 * 9.81 * (0.5 - y)
    e = hydrostatic.hydrostatic_error(y, exact, 1000, 9.81, 0.5, 0.025)
    assert e["rel_l2"] < 1e-12 and e["slope_ratio"] == pytest.approx(1.0)
    assert e["slope_ratio_bulk"] == pytest.approx(1.0)
    assert e["surface_from_fit"] == pytest.approx(0.5) and e["bottom_ratio"] == pytest.approx(1.0)
    steep = 1.1 * exact
    e2 = hydrostatic.hydrostatic_error(y, steep, 1000, 9.81, 0.5, 0.025)
    assert e2["slope_ratio"] == pytest.approx(1.1) and e2["rel_l2"] > 0.02


def test_momenta_and_drift():
    ball = _lattice_ball(5) * 0.01
    w = np.array([0.0, 0.0, 2.0])
    v = np.array([0.1, 0.0, 0.0]) + np.cross(w, ball)
    p, l = momentum.momenta(ball + 1.0, v)
    assert p == pytest.approx([0.1, 0.0, 0.0])
    assert l[2] > 0 and abs(l[0]) < 1e-12
    series = np.array([[1.0, 0, 0], [1.0, 0, 0], [0.9, 0.1, 0]])
    assert momentum.drift(series) == pytest.approx(math.sqrt(0.02))
    assert momentum.drift(series[:2]) == 0.0
    with pytest.raises(ValueError):
        momentum.drift(np.zeros((3, 3)))


def test_leak_check_follows_the_container_pose():
    box = {"kind": "box", "position": (1.0, 0.5, 0.0), "yaw": 0.0, "size": (0.4, 1.0, 0.2)}
    inside = np.array([[1.19, 0.1, 0.09]])
    outside = np.array([[1.25, 0.1, 0.0]])
    assert stability.leaked(inside, box, 0.01) == 0
    assert stability.leaked(outside, box, 0.01) == 1
    turned = dict(box, yaw=math.pi / 2)  # the long side now lies along z
    assert stability.leaked(np.array([[1.0, 0.1, 0.18]]), turned, 0.01) == 0
    assert stability.leaked(np.array([[1.18, 0.1, 0.0]]), turned, 0.01) == 1
    glass = {"kind": "glass", "position": (0.0, 0.0, 0.0), "yaw": 0.0, "radius": 0.05}
    pts = np.array([[0.03, 0.01, 0.03], [0.04, 0.01, 0.04], [0.0, -0.01, 0.0]])
    assert stability.leaked(pts, glass, 0.005) == 2
    assert stability.leaked(outside, {"kind": "none"}, 0.01) == 0


def test_energy_and_jitter_track():
    x = np.array([[0.0, 1.0, 0.0]])
    v = np.array([[2.0, 0.0, 0.0]])
    assert stability.energy(x, v, (0.0, -9.81, 0.0)) == pytest.approx(2.0 + 9.81)
    a, b = stability.jitter_track(40, 30.0), stability.jitter_track(40, 30.0)
    assert np.array_equal(a, b)
    jumps = np.abs(np.diff(a[:, 0]))
    assert jumps.max() > 0.04  # the glitches are there


def test_stability_matrix_covers_the_issue():
    names = stability.entry_names()
    for want in ("stiff_K_x1", "stiff_K_x10", "stiff_K_x100", "stiff_K_x100_fixed_dt_2x_cfl",
                 "surface_tension_x100", "viscosity_x100", "sigma_0_mu_0", "container_teleport",
                 "container_shake_10g", "container_spin", "tracking_jitter", "zero_particles", "one_particle",
                 "all_at_one_point", "overlapping_wall", "long_run_100000_steps"):
        assert want in names
    assert len(set(names)) == len(names)
    by = {e.name: e for e in stability.entries()}
    for name, e in list(by.items()):
        if not e.may_refuse and e.cfl == 0.4:
            assert by[f"{name}_cfl0.6"].cfl == 0.6  # the shipped scenes' step, too
    assert "zero_particles_cfl0.6" not in by


def test_refusing_an_entry_written_to_run_is_a_failure():
    by = {e.name: e for e in stability.entries(quick=True)}
    err = ValueError("surface tension step too small")
    expected = stability._refused({"case": "surface_tension_x100"}, by["surface_tension_x100"], err, 0.0)
    assert expected["ok"] is False and "a run was expected" in expected["detail"]
    allowed = stability._refused({"case": "zero_particles"}, by["zero_particles"], err, 0.0)
    assert allowed["ok"] is True and allowed["status"] == "refused"
    silent = stability._refused({"case": "zero_particles"}, by["zero_particles"], ValueError(""), 0.0)
    assert silent["ok"] is False  # a refusal needs a message


def test_every_case_has_three_levels_and_valid_scenes():
    import sim
    from app.validation import CASES, VARIANTS

    for name in CASES:
        mod = __import__(f"app.validation.{name}", fromlist=["LEVELS"])
        assert len(mod.LEVELS) >= 3 and list(mod.LEVELS) == sorted(mod.LEVELS)
        for v in VARIANTS:
            cfg = sim.PhysicsConfig.from_scene(mod.scene(mod.LEVELS[0], v))
            assert cfg.pressure == v
