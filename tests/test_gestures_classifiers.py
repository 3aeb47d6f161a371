"""Wave and push classifiers on synthetic landmark trajectories (pure numpy, no MediaPipe)."""

import numpy as np
import pytest
from gestures_hands import hand, push_fn, trajectory, wave_fn

from gestures.classifiers import GestureClassifier, PushDetector, Sample, WaveDetector


def events(traj):
    g = GestureClassifier()
    out = []
    for t, hands in traj:
        if hands:
            out += [(round(t, 3), e) for e in g.update(t, hands[0])]
    return out


def names(traj):
    return [e for _, e in events(traj)]


@pytest.mark.parametrize("hz", [0.8, 1.5, 2.5])
def test_wave_once_per_episode(hz):
    ev = events(trajectory(wave_fn(hz, 0.8), 4.0))
    assert [e for _, e in ev] == ["wave"]
    # two reversals (0.75 cycle after the onset at 0.3 s), then most of the third swing
    assert 0.3 + 0.8 / hz <= ev[0][0] <= 0.3 + 1.2 / hz + 0.15


def test_wave_latency_from_the_first_swing():
    # a 1.2 Hz wave, the common speed, is recognised within 1.0 s of its onset
    ev = events(trajectory(wave_fn(1.2, 0.8, start=0.5), 4.0))
    assert [e for _, e in ev] == ["wave"] and ev[0][0] - 0.5 <= 1.0


def test_one_big_sweep_with_a_wiggle_is_not_a_wave():
    # 3 palm widths across, a 0.6 palm width wiggle back, then on: swings too unequal
    xs = [0, 0.4, 0.7, 0.75, 0.65, 0.8, 1.0]
    fn = lambda t: hand(150 + 180 * np.interp(t, np.linspace(0.3, 1.5, len(xs)), xs), 240, 60)  # noqa: E731
    assert names(trajectory(fn, 3.0)) == []


def test_wave_is_distance_independent():
    for pw in (35.0, 70.0, 140.0):
        assert names(trajectory(wave_fn(1.5, 0.8, pw=pw), 3.0)) == ["wave"]


@pytest.mark.parametrize("case", [
    dict(hz=0.4, amp_pw=1.0),  # too slow
    dict(hz=4.5, amp_pw=0.8),  # too fast
    dict(hz=1.5, amp_pw=0.15),  # swing below half a palm width
    dict(hz=1.5, amp_pw=1.0, vertical=True),
    dict(hz=1.5, amp_pw=0.8, open_=False),  # a fist waving
])
def test_not_a_wave(case):
    assert "wave" not in names(trajectory(wave_fn(**case), 4.0))


def test_single_swipe_and_drift_are_not_waves():
    swipe = lambda t: hand(150 + 300 * min(max((t - 0.5) / 0.5, 0), 1), 240, 60)  # noqa: E731
    there_and_back = lambda t: hand(150 + 300 * min(max((t - 0.5) / 0.5, 0), 1)  # noqa: E731
                                    - 300 * min(max((t - 2.0) / 0.5, 0), 1), 240, 60)
    drift = lambda t: hand(100 + 120 * t, 240, 60)  # noqa: E731
    for fn in (swipe, there_and_back, drift):
        assert names(trajectory(fn, 3.5)) == []


def test_new_episode_after_pause_fires_again():
    f1, f2 = wave_fn(1.5, 0.8, start=0.3, stop=2.3), wave_fn(1.5, 0.8, start=4.0, stop=6.0)
    traj = trajectory(lambda t: f1(t) if t < 3.0 else f2(t), 6.5)
    assert names(traj) == ["wave", "wave"]


def test_noisy_still_hand_gives_nothing():
    rng = np.random.default_rng(1)
    assert events(trajectory(lambda t: hand(320, 240, 60, noise=0.02, rng=rng), 6.0)) == []


def test_push_fires_once():
    ev = events(trajectory(push_fn(1.0, 1.7, 1.0, 1.5), 3.0))
    assert [e for _, e in ev] == ["push"]
    assert 1.0 < ev[0][0] <= 1.6  # recognised while the hand is still coming


@pytest.mark.parametrize("fn", [
    push_fn(1.0, 1.6, 0.8, 3.8),  # slow approach: 60 % over 3 s
    push_fn(1.7, 1.0, 1.0, 1.5),  # pulling away
    push_fn(1.0, 1.2, 1.0, 1.3),  # too small a change
    push_fn(1.0, 1.7, 1.0, 1.5, drift_pw_s=4.0),  # mostly lateral motion
])
def test_not_a_push(fn):
    assert "push" not in names(trajectory(fn, 3.0))


def test_push_rearms_after_the_hand_is_still():
    def size(t):  # 60 -> 90 px at 0.8-1.2 s, held, then 90 -> 135 px at 2.5-2.9 s
        return 60 * np.interp(t, [0.8, 1.2, 2.5, 2.9], [1.0, 1.5, 1.5, 2.25])

    assert names(trajectory(lambda t: hand(320, 240, size(t)), 4.0)) == ["push", "push"]
    # without the rest in between it is one long push, one event
    long = trajectory(lambda t: hand(320, 240, 60 * np.interp(t, [0.8, 2.0], [1.0, 2.4])), 3.0)
    assert names(long) == ["push"]


def test_push_needs_a_settled_track():
    # the hand appears (first detections are small) and immediately grows: no push
    traj = trajectory(push_fn(1.0, 1.6, 0.0, 0.3), 2.0)
    assert names(traj) == []


def test_gap_in_tracking_does_not_fake_a_push():
    # lost for 0.2 s, found again 40 % larger (closer): not a push, the track starts anew
    traj = trajectory(lambda t: hand(320, 240, 60 if t < 1.0 else 84), 3.0, gaps=((1.0, 1.2),))
    assert names(traj) == []


def test_detectors_on_raw_samples():
    w = WaveDetector()
    seen = [w.update(Sample(i / 30, 300 + 60 * np.sin(2 * np.pi * 1.5 * i / 30), 200, 80, True))
            for i in range(90)]
    assert any(seen)
    p = PushDetector()
    fired = [p.update(Sample(i / 30, 300, 200, 60 * (1 + max(0, i - 30) / 20), True)) for i in range(60)]
    assert sum(fired) == 1


def test_wave_rides_through_short_tracking_gaps():
    # a fast wave lost for 0.2 s around every other turn (blur in dim light) is still one wave
    gaps = tuple((0.3 + k / 2.0 + 0.05, 0.3 + k / 2.0 + 0.25) for k in range(5))
    assert names(trajectory(wave_fn(2.0, 0.8), 3.0, gaps=gaps)) == ["wave"]
    # a longer loss restarts: two swings, 0.7 s lost, one swing is not a wave
    f = wave_fn(1.5, 0.8)
    assert names(trajectory(f, 3.0, gaps=((0.75, 1.45), (1.85, 3.0)))) == []


def _fresh(fn, appear: float, small: float = 0.75, frames: int = 3):
    """The hand from `appear` on; its first `frames` detections `small` x its true size."""
    def f(t):
        if t < appear:
            return None
        h = fn(t)
        k = int(round((t - appear) * 30))
        return hand(*h.palm_center_px, h.palm_width * (small if k < frames else 1.0)) if k < frames else h
    return f


def test_push_right_after_the_hand_appears():
    # the hand appears at 0.5 s and pushes 0.3 s later: recognised, while it is still coming
    ev = events(trajectory(_fresh(push_fn(1.0, 1.7, 0.8, 1.2), 0.5), 2.5))
    assert [e for _, e in ev] == ["push"] and 0.8 < ev[0][0] <= 1.3


def test_push_that_starts_as_the_hand_appears():
    # found at 0.5 s already coming closer (first detections 25 % small), 1.0 -> 1.9 over 0.35 s:
    # most of it happens inside the settle window, the growth still counts
    ev = events(trajectory(_fresh(push_fn(1.0, 1.9, 0.55, 0.9), 0.5), 2.5))
    assert [e for _, e in ev] == ["push"] and ev[0][0] <= 1.0


@pytest.mark.parametrize("small", [0.6, 0.75, 0.9])
def test_fresh_detection_size_jump_is_not_a_push(small):
    # first landmarks up to 40 % small, then the true size, held: nothing
    assert names(trajectory(_fresh(push_fn(1.0, 1.0, 0.0, 1.0), 0.5, small=small, frames=5), 2.5)) == []
    # the same after a short loss in the middle of a still hand
    traj = trajectory(_fresh(push_fn(1.0, 1.0, 0.0, 1.0), 0.5, small=small, frames=5), 3.0,
                      gaps=((1.5, 1.7),))
    assert names(traj) == []


def test_push_lost_for_a_frame_mid_push_still_fires():
    # dim light: the pushing hand smears and is lost for one frame at 1.2x its size; found again
    # (a fresh detection) it goes on growing to 1.7x: the growth from before the loss counts
    traj = trajectory(push_fn(1.0, 1.7, 1.0, 1.5), 3.0, gaps=((1.13, 1.16),))
    ev = events_missed(traj)
    assert [e for _, e in ev] == ["push"] and ev[0][0] >= 1.45  # once the new track has settled


def test_found_small_and_lost_before_settling_is_not_a_push():
    # first detection 0.73x the hand's size for 0.2 s, one lost frame, then its true size: the
    # sizes before the loss had not settled, so the step up to the true size is no push
    def fn(t):
        return hand(320, 240, 30 if t < 0.3 else 41) if t >= 0.07 else None

    assert names_missed(trajectory(fn, 2.0, gaps=((0.27, 0.3),))) == []


def events_missed(traj):
    """As events(), telling the classifier when a frame went by without the hand (as the
    interaction does)."""
    g = GestureClassifier()
    out, missed = [], False
    for t, hands in traj:
        if hands:
            out += [(round(t, 3), e) for e in g.update(t, hands[0], missed=missed)]
        missed = not hands
    return out


def names_missed(traj):
    return [e for _, e in events_missed(traj)]


def test_a_smeared_swipe_that_stops_is_not_a_push():
    # dim light: a fast swipe (12 palm widths/s) smears the hand and its landmarks come out 0.7x
    # its size; once it stops they take 0.3 s to grow back: not a push
    def fn(t):
        u = min(max((t - 0.5) / 0.3, 0.0), 1.0)
        k = 0.7 if 0.5 <= t < 0.85 else 0.7 + 0.3 * min((t - 0.85) / 0.3, 1.0) if t >= 0.85 else 1.0
        return hand(200 + 4 * 40 * u, 240, 40 * k)

    assert names(trajectory(fn, 2.5)) == []


def test_push_after_a_fast_move_still_fires():
    # the hand moves fast into place, rests 0.3 s, then pushes: the sizes at rest are the base
    def fn(t):
        u = min(max((t - 0.5) / 0.3, 0.0), 1.0)
        return hand(200 + 4 * 40 * u, 240, 40 * np.interp(t, [1.1, 1.5], [1.0, 1.7]))

    assert names(trajectory(fn, 2.5)) == ["push"]


def test_a_smeared_wave_about_the_wrist_is_not_a_push():
    # a 2 Hz wave pivoting about the wrist (the palm centre stays, the fingertips sweep) in dim
    # light: at each fast mid-swing the landmarks come out 0.65x the hand; when it stops, its
    # true size is no push
    def fn(t):
        if t >= 1.5:
            return hand(320, 240, 40)
        ph = 2 * np.pi * 2.0 * t
        return hand(320, 240, 40 * (1 - 0.35 * abs(np.cos(ph))), angle_deg=25 * np.sin(ph))

    assert "push" not in names(trajectory(fn, 3.0))


def test_a_size_that_snaps_up_in_a_fast_swing_is_not_a_push():
    # the landmarks of a still hand stay 0.72x its size for a second, then snap to it during the
    # first fast swing of a wave, which comes back over where the hand rested: not a push
    def fn(t):
        x = 320 + 60 * np.sin(2 * np.pi * 1.3 * (t - 1.0)) if t >= 1.0 else 320
        return hand(x, 240, 41 if t >= 1.15 else 29.5)

    assert "push" not in names(trajectory(fn, 2.5))


def test_single_sightings_between_losses_are_no_wave_turns():
    # a small hand found now and then (dim light, a signer's 28 px hand): a steady stretch, then
    # single sightings a palm width apart with losses either side, read as swings across the gaps
    pw, seen = 28.0, {}
    for i in range(20, 35):
        seen[i] = 285.0 if i < 23 else 308.0 if i < 29 else 296.0
    seen.update({38: 281.0, 45: 309.0, 54: 294.0, 55: 292.0})
    traj = [(i / 30, [hand(seen[i], 215.0, pw)] if i in seen else []) for i in range(70)]
    assert names(traj) == []
    # a dim wave seen around its turns for a few frames each, lost in the fast swings between them
    turns = [(0.3 + k / 3.0, 320.0 + (30.0 if k % 2 else -30.0)) for k in range(6)]

    def at(t):
        x = [x for tk, x in turns if abs(t - tk) < 0.06]
        return [hand(x[0], 240.0, 60.0)] if x else []
    assert names([(i / 30, at(i / 30)) for i in range(80)]) == ["wave"]


def _settled(fn, appear: float, settled: bool):
    """The hand from `appear` on, its first sighting flagged as the tracker's settled size."""
    def f(t):
        if t < appear:
            return None
        h = fn(t)
        h.settled = settled and int(round((t - appear) * 30)) == 0
        return h
    return f


def test_push_found_halfway_grows_from_a_settled_first_size():
    # found mid-push at 1.2x (1.0 -> 2.0 over 0.5-1.0 s), 1.67x still to come: from a size the
    # tracker re-measured until it held it counts; from a first guess (up to 25 % small) 1.25x
    # is all it can be sure of, so nothing
    push = push_fn(1.0, 2.0, 0.5, 1.0, pw=50)
    assert names(trajectory(_settled(push, 0.6, True), 2.5)) == ["push"]
    assert names(trajectory(_settled(push, 0.6, False), 2.5)) == []


def _looked_back(fn, appear: float, step: float = 0.1, back: float = 0.5, shown=None):
    """The hand from `appear` on, found there as a first guess 25 % small; that first sighting
    carries the tracker's readings of it in the frames before (every `step` s, `back` s;
    `shown(t)`: the reading's hand at t, default fn's)."""
    shown = shown or fn

    def f(t):
        if t < appear:
            return None
        k = int(round((t - appear) * 30))
        h = fn(t)
        if k > 0:
            return h
        h = hand(*h.palm_center_px, 0.75 * h.palm_width)
        ts = [appear - step * j for j in range(int(round(back / step)), 0, -1)]
        h.before = tuple((u, shown(u).palm_width, shown(u).palm_shape, *map(float, shown(u).palm_center_px))
                         for u in ts)
        return h
    return f


def test_a_push_found_late_grows_from_the_sizes_read_in_the_frames_before():
    # found at 1.0 s, 1.5x into a 1.0 -> 2.0 push (0.6-1.1 s): from the first guess's cap the
    # 1.33x left is short of a sure push... it fires on the readings of the frames before
    push = push_fn(1.0, 2.0, 0.6, 1.1, pw=50)
    assert names(trajectory(_looked_back(push, 1.0), 2.5)) == ["push"]
    assert names(trajectory(_fresh(push, 1.0), 2.5)) == []


def test_readings_of_the_frames_before_of_a_still_hand_are_no_push():
    # a still hand found late (first guesses 25 % small, then its size): the readings before
    # were its size, so the fresh detection's jump is no growth
    still = push_fn(1.0, 1.0, 0.0, 1.0, pw=60)
    assert names(trajectory(_looked_back(still, 0.8), 2.5)) == []


def test_readings_of_a_hand_rising_into_view_are_no_base_where_it_stops():
    # the hand rose from 3 palm widths below, read 0.7x its size while it rose (a slanted view),
    # and stays where it was found: no push from sizes read where it is no more
    rise = lambda t: hand(320, 240 + max(0.0, 180 * (0.8 - t)), 60 * (0.7 if t < 0.8 else 1.0))  # noqa: E731
    still = push_fn(1.0, 1.0, 0.0, 1.0, pw=60)
    assert names(trajectory(_looked_back(still, 0.8, shown=rise), 2.5)) == []


def test_a_settled_first_size_that_holds_is_not_a_push():
    for appear in (0.3, 0.5):
        assert names(trajectory(_settled(push_fn(1.0, 1.0, 0.0, 1.0), appear, True), 2.5)) == []


def test_a_single_sighting_turn_inside_a_wave_does_not_end_its_episode():
    # the hand lost for 0.2 s either side of one turn in the middle of a long wave: that turn
    # does not count, but the wave goes on and is still one wave
    turn = 0.3 + 2.25 / 1.5
    gaps = ((turn - 0.2, turn - 0.017), (turn + 0.017, turn + 0.2))
    assert names(trajectory(wave_fn(1.5, 0.8), 4.5, gaps=gaps)) == ["wave"]


def _shifted(traj, k):
    """The same trajectory k frames later (the time stamps of a replay that starts elsewhere)."""
    return [((round(t * 30) + k) / 30, hs) for t, hs in traj]


def test_a_push_lost_for_two_frames_is_bridged_whatever_the_time_stamps():
    # a push lost for two frames past 1.2x, found again larger: across a gap of three frame
    # steps (0.1 s give or take rounding: (i + 3) / 30 - i / 30 is above 0.1 for some i) the
    # sizes from before stay the base and it fires; a history restarted there counts its first
    # 0.25 s as the largest size seen and misses it. The same at every start frame.
    push = push_fn(1.0, 1.6, 1.0, 1.5, pw=40)
    base = trajectory(push, 2.5)
    gap = next(i for i, (t, _) in enumerate(base) if push(t).palm_width > 1.2 * 40)
    traj = [(t, [] if gap <= i < gap + 2 else hs) for i, (t, hs) in enumerate(base)]
    assert [k for k in range(40) if names_missed(_shifted(traj, k)) != ["push"]] == []


def test_a_wave_turn_lost_for_two_frames_either_side_counts_whatever_the_time_stamps():
    # a dim wave seen at each turn in one frame, lost for two frames either side of it: that is
    # no single sighting between losses over 0.1 s, and the wave is found at every start frame
    base = trajectory(wave_fn(1.25, 0.8, pw=50), 3.0)
    xs = [hs[0].palm_center_px[0] for _, hs in base]
    turns = [i for i in range(1, len(xs) - 1) if (xs[i] - xs[i - 1]) * (xs[i + 1] - xs[i]) < 0]
    assert len(turns) >= 3
    lost = {j for i in turns for j in (i - 2, i - 1, i + 1, i + 2)}
    traj = [(t, [] if i in lost else hs) for i, (t, hs) in enumerate(base)]
    got = {k: names_missed(_shifted(traj, k)) for k in range(40)}
    assert {k: g for k, g in got.items() if g != ["wave"]} == {}


def test_a_single_sighting_first_extreme_is_no_turn():
    # the first extreme of a run is tested as a single sighting too: a small hand seen steadily,
    # then once a palm width off between two losses, then steadily again swinging back: the
    # jump across the gaps is no turn, so two swings later there is still no wave
    pw = 28.0
    seen = {i: 285.0 for i in range(6)}
    seen[12] = 310.0
    seen.update({i: 290.0 - 2.0 * (i - 20) for i in range(20, 25)})
    seen.update({i: 305.0 for i in range(30, 35)})
    wd = WaveDetector()
    got = [wd.update(Sample(i / 30, seen[i], 215.0, pw, True)) for i in sorted(seen)]
    assert not any(got)


def test_a_wave_lost_for_longer_than_the_bridge_is_still_one_wave():
    # dim light: the waving hand is lost for 0.7 s in the middle of a long wave (longer than the
    # 0.5 s a gap is bridged: the histories restart) and waves on: the episode under way goes on
    # (no turn for under wave_end_s), so it is one wave; after a longer pause it is a new one
    assert names(trajectory(wave_fn(1.5, 0.8), 5.0, gaps=((2.0, 2.7),))) == ["wave"]
    assert names(trajectory(wave_fn(1.5, 0.8), 5.5, gaps=((2.0, 3.4),))) == ["wave", "wave"]


def _creep(flagged: set[int]):
    """A still hand read at 46 px for 1.2 s whose landmarks then creep to its 62 px over four
    frames (dim6_02); the frames in `flagged` are reported `creeping` by the tracker."""
    sizes = [46.0, 49.0, 53.0, 59.0, 62.0]

    def f(t):
        k = int(round(t * 30)) - 36
        h = hand(320, 240, sizes[min(max(k, 0), 4)])
        h.creeping = k in flagged
        return h
    return f


def test_landmarks_creeping_up_to_a_still_hands_size_are_no_push():
    assert names(trajectory(_creep(set()), 2.5)) == ["push"]  # read as sizes alone: a push
    # the tracker's re-run grew the reading at 53 px again: no size before it is a base below it
    assert names(trajectory(_creep({2}), 2.5)) == []
    # a push whose growth came out creeping in one frame only, early on, is still a push
    push = push_fn(1.0, 2.0, 0.8, 1.3, pw=50)

    def flagged(t):
        h = push(t)
        h.creeping = int(round(t * 30)) == 25
        return h
    assert names(trajectory(flagged, 2.5)) == ["push"]


def squashed(h, ky: float):
    """The hand's landmarks with their vertical offsets from the palm centre scaled by ky: the
    misshapen palm a blurred hand's landmarks come out as (shorter palm, smaller width)."""
    lm = h.landmarks.copy()
    cy = h.palm_center[1]
    lm[:, 1] = cy + (lm[:, 1] - cy) * ky
    return type(h)(lm, h.world, h.image_size, h.handedness, h.score)


def blurred_then_sharp(t):
    # a still open hand of 80 px whose landmarks, blurred in a vertical swing, read misshapen
    # and about 0.7x its size for 0.4 s, then sharp again
    h = hand(320, 240, 80)
    return squashed(h, 0.45) if 0.8 <= t < 1.2 else h


def test_palm_shape_holds_for_scale_and_rotation_not_for_a_misshapen_palm():
    a, b = hand(320, 240, 40), hand(200, 200, 90, angle_deg=30)
    assert a.palm_shape == pytest.approx(b.palm_shape, rel=1e-6) and a.palm_shape > 0.5
    from gestures.config import DEFAULT

    c = squashed(a, 0.45)
    assert c.palm_width < 0.8 * a.palm_width
    assert abs(np.log(c.palm_shape / a.palm_shape)) > DEFAULT.push_shape_tol


def test_a_blurred_hands_misshapen_sizes_are_no_base_for_a_push():
    from dataclasses import replace

    from gestures.config import DEFAULT

    traj = trajectory(blurred_then_sharp, 2.5)
    h, s = hand(320, 240, 80), squashed(hand(320, 240, 80), 0.45)
    assert h.palm_width / s.palm_width > 1.35  # a push's growth, were the blurred size trusted
    assert names(traj) == []
    g = GestureClassifier(replace(DEFAULT, push_shape_tol=float("inf")))  # without the test
    assert [e for t, hs in traj if hs for e in g.update(t, hs[0])] == ["push"]


def test_a_push_of_a_hand_whose_palm_reads_misshapen_throughout_still_fires():
    # proportions off (a tilted hand), but the same all along: a push
    def fn(t):
        return squashed(push_fn(1.0, 1.7, 0.8, 1.3)(t), 0.6)

    assert names(trajectory(fn, 2.5)) == ["push"]
