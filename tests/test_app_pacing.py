"""Frame pacing: intervals from source timestamps, dropped frames, the slow-motion factor."""

from __future__ import annotations

import pytest

from app.pacing import Pacer


def test_interval_comes_from_timestamps_not_the_clock():
    p = Pacer(fps=30.0, fixed=1.0)
    ts = [0.0, 1 / 30, 2 / 30, 4 / 30, 5 / 30]  # one frame missing between 2 and 4
    iv = [p.interval(t) for t in ts]
    assert iv[0] == pytest.approx(1 / 30)  # first frame: one nominal frame
    assert iv[1:] == pytest.approx([1 / 30, 1 / 30, 2 / 30, 1 / 30])
    assert p.dropped == 1
    assert sum(iv) == pytest.approx(5 / 30 + 1 / 30 - 0.0)  # sim time covers the gap honestly


def test_time_going_backwards_or_a_long_gap_counts_one_frame():
    p = Pacer(fps=25.0)
    p.interval(10.0)
    assert p.interval(0.0) == pytest.approx(0.04)  # a camera reopened, its clock restarted
    assert p.interval(5.0) == pytest.approx(0.04)  # a 5 s hole is not simulated in one frame
    assert p.dropped == 0


def test_fixed_factor_never_moves():
    p = Pacer(fps=30.0, fixed=0.5)
    for _ in range(10):
        p.observe(sim_wall=0.5, sim_interval=1 / 60, frame_wall=0.6)
    assert p.factor == 0.5
    assert p.sim_interval(1 / 30) == pytest.approx(1 / 60)


def test_factor_follows_measured_cost():
    # The simulation costs 2 wall s per simulated s; the rest of the loop 10 ms a frame.
    p = Pacer(fps=30.0, headroom=1.0, step=0.01, smoothing=1.0)
    budget = 1 / 30
    f = p.observe(sim_wall=2.0 * budget, sim_interval=budget, frame_wall=2.0 * budget + 0.010)
    expected = (budget - 0.010) / (2.0 * budget)
    assert f == pytest.approx(expected, abs=0.011)
    assert f <= expected  # quantised downwards: stays inside the budget
    # After the factor is applied, the predicted frame time fits the budget.
    assert 2.0 * f * budget + 0.010 <= budget + 1e-9


def test_factor_is_capped_at_real_time_and_floored():
    fast = Pacer(fps=30.0)
    for _ in range(5):
        fast.observe(sim_wall=0.001, sim_interval=1 / 30, frame_wall=0.002)
    assert fast.factor == 1.0  # never faster than real time
    slow = Pacer(fps=30.0, min_factor=0.2)
    for _ in range(5):
        slow.observe(sim_wall=1.0, sim_interval=1 / 30, frame_wall=1.0)
    assert slow.factor == 0.2


def test_factor_converges_when_cost_changes():
    p = Pacer(fps=30.0)
    rate = 1.0  # wall s per sim s
    for _ in range(40):
        dt = p.sim_interval(1 / 30)
        p.observe(sim_wall=rate * dt, sim_interval=dt, frame_wall=rate * dt + 0.005)
    f1 = p.factor
    rate = 4.0
    for _ in range(40):
        dt = p.sim_interval(1 / 30)
        p.observe(sim_wall=rate * dt, sim_interval=dt, frame_wall=rate * dt + 0.005)
    assert f1 > p.factor
    assert rate * p.factor / 30 + 0.005 <= p.budget * p.headroom + 1e-9


def test_bad_fps_is_refused():
    with pytest.raises(ValueError):
        Pacer(fps=0.0)


def test_container_drive_limits_speed_and_acceleration_and_stops_on_target():
    import numpy as np

    from app.loop import ContainerDrive

    d = ContainerDrive(max_speed=0.6, max_accel=3.0)
    assert d.step(None, (0.0, 0.0, 0.0), 1 / 30) is None  # nobody drives: leave it to the sim
    dt = 1 / 60
    pos, vel = [np.zeros(3)], [np.zeros(3)]
    for _ in range(240):  # 4 s towards a target 0.5 m away
        p = np.array(d.step((0.5, 0.0, 0.0), pos[-1], dt))
        vel.append((p - pos[-1]) / dt)
        pos.append(p)
    v = np.array(vel)
    a = np.diff(v, axis=0) / dt
    assert np.linalg.norm(v, axis=1).max() <= 0.6 + 1e-9
    assert np.linalg.norm(a, axis=1).max() <= 3.0 + 1e-6
    assert pos[-1][0] == pytest.approx(0.5, abs=1e-3)  # arrived, no overshoot
    assert max(p[0] for p in pos) <= 0.5 + 1e-3
    # Target gone while moving: it brakes to rest at max_accel instead of stopping dead.
    d2 = ContainerDrive(max_speed=0.6, max_accel=3.0)
    p = np.zeros(3)
    for _ in range(30):
        p = np.array(d2.step((1.0, 0.0, 0.0), p, dt))
    v0 = float(np.linalg.norm(d2.vel))
    p1 = np.array(d2.step(None, p, dt))
    assert float(np.linalg.norm(d2.vel)) == pytest.approx(v0 - 3.0 * dt, abs=1e-9)
    assert p1[0] > p[0]
