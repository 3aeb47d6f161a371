"""Interaction state machine and hand -> container mapping (pure numpy)."""

import math

import numpy as np
import pytest
from gestures_hands import hand, push_fn, trajectory, wave_fn

from gestures.interaction import ControlMapping, Interaction, MappingError


def run(traj, **kw):
    inter = Interaction(**kw)
    return inter, [(t, inter.update(t, hs, frame=i)) for i, (t, hs) in enumerate(traj)]


def visit(t):
    """Wave 0.3-2.3 s, hold still, push at 3.5-3.9 s, hold."""
    if t < 2.6:
        return wave_fn(1.5, 0.8, pw=60, stop=2.3)(t)
    return push_fn(1.0, 1.6, 3.5, 3.9, pw=60)(t)


def test_wave_engages_push_releases_then_idle():
    _, outs = run(trajectory(visit, 5.0))
    evs = [(round(t, 2), e.gesture, o.state) for t, o in outs for e in o.events]
    assert [(g, s) for _, g, s in evs] == [("wave", "engaged"), ("push", "released")]
    states = [o.state for _, o in outs]
    assert states[0] == "idle" and states[-1] == "idle"
    t_push = evs[1][0]
    # RELEASED is held for released_hold_s, then IDLE
    assert all(o.state == "released" for t, o in outs if t_push <= t < t_push + 0.45)


def test_lost_hand_ends_engagement():
    _, outs = run(trajectory(wave_fn(1.5, 0.8), 6.0, gaps=((2.5, 6.0),)))
    state_at = {round(t, 2): o.state for t, o in outs}
    assert state_at[2.4] == "engaged"
    assert state_at[3.5] == "engaged"  # 1.0 s without a hand: still engaged
    assert state_at[4.2] in ("released", "idle")  # > 1.5 s: ended
    assert not any(o.events for t, o in outs if t > 2.5)


def test_push_without_engagement_changes_nothing():
    _, outs = run(trajectory(push_fn(1.0, 1.7, 1.0, 1.5), 3.0))
    assert [e.gesture for _, o in outs for e in o.events] == ["push"]
    assert all(o.state == "idle" and o.control.target is None for _, o in outs)


def test_control_is_mirrored_and_speed_limited():
    m = ControlMapping(x_range=(-0.3, 0.3), y_range=(0.0, 0.2), z=0.1, max_speed=0.5, active=(0.0, 1.0))
    # hand on the image's left = the visitor's right in a selfie view = scene +x
    assert m.target(np.array([0.0, 0.5]))[0] == pytest.approx(0.3)
    assert m.target(np.array([1.0, 0.5]))[0] == pytest.approx(-0.3)
    assert m.target(np.array([0.5, 0.0]))[1] == pytest.approx(0.2)  # image top = scene up
    assert m.target(np.array([0.5, 0.5]))[2] == pytest.approx(0.1)

    def fn(t):  # wave to engage, then jump to the far left of the image
        return wave_fn(1.5, 0.8, pw=60, stop=2.3)(t) if t < 2.6 else hand(40, 240, 60)

    _, outs = run(trajectory(fn, 5.0), mapping=m)
    tgts = [(t, np.array(o.control.target)) for t, o in outs if o.control.target is not None]
    assert tgts, "engaged frames carry a target"
    steps = [np.linalg.norm(b - a) / (tb - ta) for (ta, a), (tb, b) in zip(tgts, tgts[1:], strict=False)]
    assert max(steps) <= 0.5 + 1e-9
    assert tgts[-1][1][0] > 0.2  # reached the +x side in the end
    for _, o in outs:
        if o.control.target is not None:
            assert np.linalg.norm(o.control.velocity) <= 0.5 + 1e-9


def test_force_follows_hand_motion():
    m = ControlMapping(force_gain=10.0, active=(0.0, 1.0))
    _, outs = run(trajectory(wave_fn(1.5, 0.8, pw=60), 3.0), mapping=m)
    forces = [np.array(o.control.force) for _, o in outs if o.state == "engaged"]
    assert max(np.abs(f[0]) for f in forces) > 0.1
    assert all(f[2] == 0.0 for f in forces)
    assert all(np.allclose(o.control.force, 0) for _, o in outs if o.state != "engaged")


def test_engaged_hand_keeps_control_when_a_bigger_hand_appears():
    def fn(t):
        return wave_fn(1.5, 0.8, pw=50, cx=200)(t)

    traj = trajectory(fn, 4.0)
    for t, hs in traj:
        if t > 2.5:
            hs.append(hand(500, 200, 110))  # someone closer to the camera walks in
    _, outs = run(traj)
    late = [o for t, o in outs if t > 2.6]
    assert all(o.state == "engaged" for o in late)
    assert all(o.hand.palm_width < 80 for o in late)


def test_idle_follows_the_largest_hand():
    traj = [(i / 30, [hand(200, 240, 40), hand(450, 240, 90)]) for i in range(10)]
    _, outs = run(traj)
    assert outs[-1][1].hand.palm_width > 80


def test_mapping_from_dict_and_errors():
    m = ControlMapping.from_dict({"x_range": [-0.2, 0.25], "y_range": [0, 0.1], "z": 0.05, "max_speed": 2,
                                  "force_gain": 3.0, "active": [0.1, 0.9], "home": [0, 0, 0]})
    assert m.x_range == (-0.2, 0.25) and m.max_speed == 2.0 and m.home == (0.0, 0.0, 0.0)
    assert ControlMapping.from_dict({}) == ControlMapping()
    bad = [({"x_rang": [0, 1]}, "gestures.x_rang"), ({"x_range": [1, 0]}, "gestures.x_range"),
           ({"y_range": 3}, "gestures.y_range"), ({"max_speed": 0}, "gestures.max_speed"),
           ({"z": "up"}, "gestures.z"), ({"force_gain": -1}, "gestures.force_gain"),
           ({"active": [0.5, 1.5]}, "gestures.active"), ({"home": [0, 1]}, "gestures.home"),
           ({"z": math.nan}, "gestures.z"), ({"max_speed": True}, "gestures.max_speed")]
    for d, key in bad:
        with pytest.raises(MappingError, match=key.replace(".", r"\.")):
            ControlMapping.from_dict(d)


def test_pure_layer_imports_no_heavy_modules():
    import subprocess
    import sys

    code = ("import sys, gestures, gestures.interaction, gestures.classifiers, gestures.recording, "
            "gestures.filters, gestures.config\n"
            "bad = [m for m in ('cv2', 'mediapipe', 'taichi') if m in sys.modules]\n"
            "assert not bad, bad")
    from pathlib import Path

    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1])


def test_fast_hand_found_again_after_a_short_loss_is_the_same_hand():
    # a 2.5 Hz wave lost for 0.2 s comes back 2.5 palm widths away: the wave is not restarted
    # (a restart would need three new swings and miss it)
    gaps = tuple((0.35 + 0.4 * k, 0.55 + 0.4 * k) for k in range(4))
    _, outs = run(trajectory(wave_fn(2.5, 1.5, pw=60), 2.0, gaps=gaps))
    assert [e.gesture for _, o in outs for e in o.events] == ["wave"]


def _with_fist(traj, cx=150.0, pw=45.0):
    return [(t, hs + [hand(cx, 420, pw, open_=False)]) for t, hs in traj]


def test_blurred_wave_is_waited_for_while_a_bystanders_fist_is_in_view():
    # a 2 Hz wave lost in the middle of every swing (blur) while a fist stays in view: the fist
    # must not take over in the gaps (each switch would restart the wave's history)
    gaps = tuple((0.3 + 0.25 * k + 0.06, 0.3 + 0.25 * k + 0.19) for k in range(10))
    _, outs = run(_with_fist(trajectory(wave_fn(2.0, 1.2, pw=40, start=0.3), 3.0, gaps=gaps)))
    assert [e.gesture for _, o in outs for e in o.events] == ["wave"]
    gap_frames = [o for t, o in outs if any(a + 0.02 < t < b for a, b in gaps)]
    assert gap_frames and all(o.hand is None for o in gap_frames)


def test_a_hand_that_left_slowly_is_replaced_after_a_frame_or_two():
    def fn(t):
        return hand(400, 240, 60) if t < 1.0 else None

    outs = run(_with_fist(trajectory(fn, 1.5)))[1]
    after = [o for t, o in outs if t > 1.11]
    assert after and all(o.hand is not None and not o.hand.is_open for o in after)


def test_a_still_hand_lost_for_two_frames_as_its_push_begins_is_waited_for():
    # dim light: the visitor's still hand drops out for two frames just as it starts to push, and
    # a signer's open hand a little larger (1.2x), reported in that gap only, is not taken in
    # its place (the push's history would restart twice, its base lost)
    push = push_fn(1.0, 1.6, 1.07, 1.6, pw=50)
    traj = [(t, [hand(150, 300, 60)] if 1.0 <= t < 1.06 else [push(t)]) for t, _ in trajectory(push, 3.0)]
    _, outs = run(traj)
    assert all(o.hand is None for t, o in outs if 1.0 <= t < 1.06)
    assert [e.gesture for _, o in outs for e in o.events] == ["push"]


def test_a_fist_never_takes_over_from_an_open_hand():
    # a bystander's big fist shows up for two frames while the visitor pushes: the push is kept
    traj = trajectory(push_fn(1.0, 1.7, 0.9, 1.4, pw=50), 2.5)
    for t, hs in traj:
        if 0.95 <= t < 1.02:
            hs.append(hand(330, 430, 120, open_=False))
    _, outs = run(traj)
    assert [e.gesture for _, o in outs for e in o.events] == ["push"]


def test_a_larger_hand_passing_close_by_is_not_the_followed_hand():
    # a still visitor's hand; a bystander's hand twice its size comes up next to it and the
    # visitor's hand drops out for a frame: the big one must not pass for the same hand (a push)
    traj = [(i / 30, [hand(320, 240, 36)]) for i in range(40)]
    for i in range(30, 36):
        traj[i] = (i / 30, [hand(300, 270, 72)] + ([] if i == 32 else traj[i][1]))
    _, outs = run(traj)
    assert not [e for _, o in outs for e in o.events]


def test_a_wave_that_hops_between_hands_is_one_wave():
    # the waving hand's track hops to a nearby fist and back twice: still one wave event
    traj = trajectory(wave_fn(1.5, 1.0, pw=50, start=0.3), 4.0)
    for t, hs in traj:
        if 1.6 <= t < 1.7 or 2.6 <= t < 2.7:
            hs[:] = [hand(120, 400, 30, open_=False)]
    _, outs = run(traj)
    assert [e.gesture for _, o in outs for e in o.events] == ["wave"]


def test_hand_found_again_small_after_one_lost_frame_is_not_a_push():
    # one frame without the hand, then MediaPipe's fresh detection comes out 30 % small for a few
    # frames and settles back: the growth back to its size is no push
    def fn(t):
        i = round(t * 30)
        if i == 30:
            return None
        return hand(320, 240, 40 - 12 * min(max(38 - i, 0) / 4, 1) if i > 30 else 40)

    _, outs = run(trajectory(fn, 2.5))
    assert not [e for _, o in outs for e in o.events]


def test_a_push_lost_for_a_frame_is_waited_for_while_a_signers_hand_is_in_view():
    # a push smeared in dim light drops out for one frame while a signer's smaller open hand is
    # in view: the signer's hand must not be taken in the gap (its history would replace the
    # push's, and the pushing hand, found again, would then count as a new hand)
    traj = trajectory(push_fn(1.0, 1.7, 1.0, 1.5, pw=50), 3.0, gaps=((1.13, 1.16),))
    traj = [(t, hs + [hand(150, 420, 30)]) for t, hs in traj]
    _, outs = run(traj)
    assert [e.gesture for _, o in outs for e in o.events] == ["push"]
    assert all(o.hand is None for t, o in outs if 1.13 <= t < 1.16)


def test_a_signers_fist_within_reach_does_not_continue_a_blurred_wave():
    # a 2 Hz wave lost for 3 frames in the middle of every swing (blur) while a signer's smaller
    # fist sits just below the wave's centre, within reach: the fist must not be followed as the
    # waving hand (its position fed to the wave breaks every swing)
    gaps = tuple((0.3 + 0.25 * k - 0.05, 0.3 + 0.25 * k + 0.05) for k in range(1, 10))
    traj = trajectory(wave_fn(2.0, 1.0, pw=45, start=0.3), 3.0, gaps=gaps)
    traj = [(t, hs + [hand(320, 290, 28, open_=False)]) for t, hs in traj]
    _, outs = run(traj)
    assert [e.gesture for _, o in outs for e in o.events] == ["wave"]


def test_a_waving_hand_that_closes_is_still_that_hand():
    # the waving hand itself reads as a fist for a frame now and then (same size, same place):
    # it is still followed, not waited for
    traj = trajectory(wave_fn(1.5, 1.0, pw=50, start=0.3), 3.0)
    for i in (20, 35, 50):
        h = traj[i][1][0]
        traj[i] = (traj[i][0], [hand(*h.palm_center_px, 50, open_=False)])
    _, outs = run(traj)
    assert all(o.hand is not None for _, o in outs)
    assert [e.gesture for _, o in outs for e in o.events] == ["wave"]


def test_the_wait_for_a_lost_hand_does_not_depend_on_the_time_stamps():
    # a still open hand lost for three frames (0.1 s after its last sighting in the third) while
    # another, smaller open hand is in view: it is waited for through all three, at every
    # start frame ((i + 3) / 30 - i / 30 is above 0.1 for some i: the wait had held 2 or 3 frames)
    held = []
    for k in range(40):
        traj = [((i + k) / 30, ([] if 20 <= i < 23 else [hand(320, 240, 55)]) + [hand(150, 400, 50)])
                for i in range(40)]
        _, outs = run(traj)
        held.append(sum(1 for _, o in outs[20:23] if o.hand is None))
    assert held == [3] * 40
