"""The scheduled tracker's decisions (gestures.scheduled) on a scene of fake hands: which model
runs on which frame, how a new hand is found while others are tracked, who is the primary.
Fake models stand in for MediaPipe (numpy only)."""

from dataclasses import dataclass

import numpy as np
import pytest
from gestures_hands import hand

from gestures.scheduled import ScheduledTracker


@dataclass
class Square:  # the fields of MediaPipe's NormalizedRect that the tracker reads and writes
    x_center: float
    y_center: float
    width: float
    height: float


class FakeModels:
    """A scene of hands (cx, cy, pw in pixels of a 640x480 picture) per frame; the detector
    finds every hand (but one marked hidden from it), the landmark model the hand whose palm lies
    in the square it is given. The picture's grey level tells which frame it is (`run`): the
    tracker may look into frames before the current one."""

    def __init__(self, scene):
        self.scene, self.frame = scene, 0
        self.stamped = True  # the picture's grey level is its frame (else self.frame is shown)
        self.calls: list[tuple[int, str]] = []

    def shown(self, rgb) -> int:
        """The frame whose picture this is."""
        return self.frame - (self.frame - int(rgb[0, 0, 0])) % 250 if self.stamped else self.frame

    def _hands(self, size, rgb, detector=False):
        W, H = size
        k = W / 640.0
        shown = self.shown(rgb)
        # (cx, cy, pw), (cx, cy, pw, open_) or (cx, cy, pw, open_, hidden from the detector)
        return [(h[0] * k / W, h[1] * k / H, h[2] * k, h[3] if len(h) > 3 else True)
                for h in self.scene(shown) if not (detector and len(h) > 4 and h[4])]

    def detect(self, rgb):
        self.calls.append((self.frame, "detect"))
        size = (rgb.shape[1], rgb.shape[0])
        return [Square(x, y, 3.5 * pw / size[0], 3.5 * pw / size[1])
                for x, y, pw, _ in self._hands(size, rgb, detector=True)]

    def landmarks(self, rgb, roi, size):
        self.calls.append((self.frame, "landmarks"))
        for x, y, pw, open_ in self._hands(size, rgb):
            if abs(x - roi.x_center) < 0.5 * roi.width and abs(y - roi.y_center) < 0.5 * roi.height:
                h = hand(x * 640, y * 480, pw, open_=open_)
                return h, Square(x, y, 3.5 * pw / 640, 3.5 * pw / 480)
        return None, None

    def close(self):
        pass


def run(scene, frames, **kw):
    models = FakeModels(scene)
    tr = ScheduledTracker(models=models, **kw)
    out = []
    for i in range(frames):
        models.frame = i
        out.append(tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0))
    return out, models.calls


def wave_x(i, x=330.0, amp=40.0, hz=1.5):
    """The x of a hand waving sideways (amp pixels, hz), at frame i."""
    return x + amp * np.sin(2 * np.pi * hz * i / 30.0)


def per_frame(calls, frames, what):
    return np.bincount([f for f, w in calls if w == what], minlength=frames)


def test_nothing_in_view_runs_only_the_detector_on_every_frame():
    out, calls = run(lambda i: [], 30)
    assert all(h == [] for h in out)
    assert per_frame(calls, 30, "detect").tolist() == [1] * 30
    assert per_frame(calls, 30, "landmarks").sum() == 0


def test_one_hand_costs_one_landmark_run_a_frame_and_a_detection_every_third():
    # a hand on the move (sideways at 2 palm widths per second)
    out, calls = run(lambda i: [(200 + 4 * i, 240, 60)], 60)
    assert all(len(h) == 1 and abs(h[0].palm_width - 60) < 3 for h in out)
    lm, det = per_frame(calls, 60, "landmarks"), per_frame(calls, 60, "detect")
    assert lm[1:].tolist() == [1] * 59  # found on frame 0 (detector, then landmarks)
    assert det[1:].sum() == 20 and det[1:].max() == 1
    assert (lm + det)[1:].max() <= 2


def test_a_hand_coming_in_while_two_are_tracked_is_found_and_takes_over_when_larger():
    signers = [(150, 200, 40), (500, 220, 38)]
    visitor = (330, 300, 70)
    out, calls = run(lambda i: signers + ([visitor] if i >= 20 else []), 60)
    first = next(i for i, hs in enumerate(out) if any(abs(h.palm_width - 70) < 3 for h in hs))
    assert 20 <= first <= 20 + 2 * 3  # within two turns of the extra run
    later = out[first + 1:]
    assert all(abs(hs[0].palm_width - 70) < 3 for hs in later)  # the primary: reported first, every frame
    lm, det = per_frame(calls, 60, "landmarks"), per_frame(calls, 60, "detect")
    assert (lm + det)[30:].mean() <= 1 + 1 / 3 + 1e-9  # one landmark run a frame, one more every third


def test_a_smaller_hand_stays_secondary_and_is_reported_on_its_turns():
    out, _ = run(lambda i: [(320, 240, 80), (120, 240, 40)], 90)
    assert all(abs(hs[0].palm_width - 80) < 3 for hs in out)
    small = [i for i, hs in enumerate(out) if len(hs) == 2]
    assert len(small) >= 90 // 9 - 1 and all(abs(out[i][1].palm_width - 40) < 3 for i in small)


def test_a_lost_primary_hands_over_to_a_tracked_secondary_after_the_interactions_wait():
    # a moving open hand lost: the secondary away from it (another hand, no larger) takes its
    # place once it has been looked for 0.5 s, as the interaction waits for a sweeping hand
    out, _ = run(lambda i: [(200 + 6 * i, 240, 80)] * (i < 40) + [(120, 240, 50)], 70)
    assert all(hs == [] for hs in out[40:55])
    assert all(len(hs) == 1 and abs(hs[0].palm_width - 50) < 3 for hs in out[57:])
    # a still one is waited for 0.1 s only (it may be reported once more as last seen: a still
    # hand is measured on alternate frames)
    out, _ = run(lambda i: [(320, 240, 80)] * (i < 40) + [(120, 240, 50)], 60)
    assert all(len(hs) == 1 and abs(hs[0].palm_width - 50) < 3 for hs in out[45:])


def test_a_wide_picture_is_searched_tile_by_tile_as_well():
    tiles_seen = []

    class Wide(FakeModels):
        def detect(self, rgb):
            tiles_seen.append(rgb.shape[:2])
            return super().detect(rgb)

    models = Wide(lambda i: [])
    tr = ScheduledTracker(models=models)
    for i in range(8):
        models.frame = i
        tr.observe_image(np.full((720, 1280, 3), i % 250, np.uint8), i / 30.0)
    assert (360, 640) in tiles_seen and (360, 360) in tiles_seen  # the whole picture, then tiles


def test_an_open_hand_takes_over_from_a_fist_it_outscores():
    class Fists(FakeModels):  # the first hand is a closed fist
        def landmarks(self, rgb, roi, size):
            h, nxt = super().landmarks(rgb, roi, size)
            if h is not None and abs(h.palm_width - 58) < 3:
                h = hand(h.palm_center_px[0], h.palm_center_px[1], 58, open_=False)
            return h, nxt

    models = Fists(lambda i: [(150, 200, 58)] + ([(400, 220, 40)] if i >= 10 else []))
    tr = ScheduledTracker(models=models)
    out = []
    for i in range(40):
        models.frame = i
        out.append(tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0))
    assert not out[5][0].is_open
    assert all(hs[0].is_open and abs(hs[0].palm_width - 40) < 3 for hs in out[25:])  # 40 > 0.6 x 58


def test_a_fist_never_takes_over_from_an_open_hand():
    class Fist(FakeModels):  # the second hand, twice as large, is a closed fist
        def landmarks(self, rgb, roi, size):
            h, nxt = super().landmarks(rgb, roi, size)
            if h is not None and abs(h.palm_width - 80) < 3:
                h = hand(h.palm_center_px[0], h.palm_center_px[1], 80, open_=False)
            return h, nxt

    models = Fist(lambda i: [(400, 220, 40)] + ([(150, 200, 80)] if i >= 10 else []))
    tr = ScheduledTracker(models=models)
    out = []
    for i in range(40):
        models.frame = i
        out.append(tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0))
    assert any(len(hs) == 2 for hs in out[10:])  # the fist is found ...
    assert all(hs[0].is_open and abs(hs[0].palm_width - 40) < 3 for hs in out)  # ... and stays secondary


def test_no_fist_takes_a_lost_open_hands_place_for_half_a_second():
    # dim light: a waving hand drops out for 6 frames in a fast swing while a signer's fist is
    # tracked as a secondary; the fist is not promoted (the detector and the landmark model on
    # the lost hand's square take turns instead), and the open hand, back, is the primary again
    fist = (150, 420, 45, False)
    out, calls = run(lambda i: [fist] + ([] if 30 <= i < 36 else [(wave_x(i), 240, 50)]), 60)
    assert all(hs == [] for hs in out[31:36])
    det, lm = per_frame(calls, 60, "detect")[31:36], per_frame(calls, 60, "landmarks")[31:36]
    assert det.tolist() == [0, 1, 0, 1, 0] and (det + lm).tolist() == [1] * 5
    assert all(hs[0].is_open and abs(hs[0].palm_width - 50) < 3 for hs in out[36:])
    # gone for good: after 0.5 s the fist is followed
    out, _ = run(lambda i: [fist] + ([] if i >= 30 else [(330, 240, 50)]), 60)
    assert all(len(hs) == 1 and not hs[0].is_open for hs in out[47:])


def test_a_hand_found_while_another_is_tracked_gets_landmarks_in_that_frame():
    # a moving visitor's hand comes in while a signer's hand is tracked: its first landmarks
    # come in the frame its detection does (a moving hand leaves the detection's square)
    out, calls = run(lambda i: [(150, 200, 60)] + ([(300 + 4 * i, 300, 50)] if i >= 20 else []), 60)
    first = next(i for i, hs in enumerate(out) if any(abs(h.palm_width - 50) < 3 for h in hs))
    found = next(f for f, w in calls if w == "detect" and f >= 20)
    assert first == found


def test_a_fist_primary_lets_the_detector_look_on_alternate_frames():
    # a signer's fist is the only hand tracked: a visitor's hand coming in is looked for at least
    # every other frame, and found within 2 frames
    fist = (400, 420, 50, False)
    out, calls = run(lambda i: [fist] + ([(250, 240, 40)] if i >= 21 else []), 60)
    det = per_frame(calls, 60, "detect")
    assert all(det[i] + det[i + 1] >= 1 for i in range(2, 20))
    first = next(i for i, hs in enumerate(out) if any(h.is_open for h in hs))
    assert first <= 23 and all(hs[0].is_open for hs in out[first + 1:])


def test_a_fist_first_detected_while_a_lost_open_hand_is_waited_for_is_not_promoted():
    # the fist comes into view just as the waving hand drops out: its bare detection, refined,
    # turns out a fist and goes back to the secondaries
    fist = (150, 420, 45, False)
    out, _ = run(lambda i: ([fist] if i >= 30 else []) + ([] if 30 <= i < 36 else [(wave_x(i), 240, 50)]), 60)
    assert all(hs == [] for hs in out[30:36])
    assert all(hs[0].is_open and abs(hs[0].palm_width - 50) < 3 for hs in out[36:])


def test_a_still_hand_is_measured_on_alternate_frames():
    # a still open hand is reported as last seen every other frame, the extra turns taking
    # those frames: a frame costs at most one model run; once it moves it is measured every frame
    out, calls = run(lambda i: [(320 + (4 * (i - 40) if i >= 40 else 0), 240, 60)], 70)
    lm, det = per_frame(calls, 70, "landmarks"), per_frame(calls, 70, "detect")
    assert all(len(hs) == 1 and abs(hs[0].palm_width - 60) < 3 for hs in out)
    assert (lm + det)[2:40].max() == 1 and lm[2:40].sum() <= 20 and det[2:40].sum() >= 12
    assert lm[43:].tolist() == [1] * 27
    assert abs(out[-1][0].palm_center_px[0] - (320 + 4 * 29)) < 1


def test_a_hand_too_small_to_take_over_waits_for_its_turn():
    # a detection's first landmarks cost up to four model runs: a new hand whose square says it
    # is well under the primary's size gets them on its own turn, not in the detection's frame
    big = lambda i: (200 + 4 * i, 240, 80)  # noqa: E731
    out, calls = run(lambda i: [big(i)] + ([(500, 300, 30)] if i >= 20 else []), 60)
    found = next(f for f, w in calls if w == "detect" and f >= 20)
    assert per_frame(calls, 60, "landmarks")[found] == 1  # the primary's own run only
    assert any(len(hs) == 2 and abs(hs[1].palm_width - 30) < 3 for hs in out[found + 1:])
    assert all(abs(hs[0].palm_width - 80) < 3 for hs in out)


def test_a_detection_measured_until_its_size_holds_is_flagged_settled():
    out, _ = run(lambda i: [(200 + 4 * i, 240, 60)], 10)
    assert out[0][0].settled and not any(hs[0].settled for hs in out[1:])

    class Growing(FakeModels):  # each run on the fresh square comes out 20 % larger: never holds
        def landmarks(self, rgb, roi, size):
            h, nxt = super().landmarks(rgb, roi, size)
            if h is not None:
                self.k = getattr(self, "k", 0.5) * 1.2
                h = hand(h.palm_center_px[0], h.palm_center_px[1], 60 * min(self.k, 1.0))
            return h, nxt

    models = Growing(lambda i: [(320, 240, 60)])
    tr = ScheduledTracker(models=models)
    assert not tr.observe_image(np.zeros((480, 640, 3), np.uint8), 0.0)[0].settled


class Hidden(FakeModels):
    """The detector misses hands flagged hidden (a blurred dim hand over a busy background);
    the landmark model finds every hand that is not lost (None: blurred out of both)."""

    def __init__(self, scene, hidden, lost):
        super().__init__(scene)
        self.hidden, self.lost = hidden, lost

    def _hands(self, size, rgb, detector=False):
        f = self.shown(rgb)
        if self.lost(f) or (detector and self.hidden(f)):
            return []
        return super()._hands(size, rgb, detector)


def test_a_lost_waving_hand_is_found_again_where_its_motion_leads():
    # a fast dim wave: the detector finds the hand only at one turn (x > 350), the landmark
    # model loses it in every fast swing (|dx| > 10 px a frame) and finds it again anywhere it
    # is given a square on it: it is looked for along its motion and found at the other turn
    x = lambda i: wave_x(i, 330.0, 60.0, 1.5)  # noqa: E731
    fast = lambda i: abs(x(i + 1) - x(i)) > 10.0  # noqa: E731
    models = Hidden(lambda i: [(x(i), 240, 40)], hidden=lambda i: x(i) < 350, lost=fast)
    tr = ScheduledTracker(models=models)
    seen = []
    for i in range(90):
        models.frame = i
        if tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0):
            seen.append(x(i))
    assert min(seen) < 300 and max(seen) > 360


def test_an_open_hand_away_from_a_lost_waving_hand_does_not_take_its_place():
    # a signer's open hand a little smaller than the visitor's, tracked as a secondary: while the
    # waving hand is lost in a fast swing it is not promoted (it would hold the primary place,
    # the detector looking every third frame only), and the waving hand is the primary again
    signer = (120, 400, 45)
    lost = lambda i: 30 <= i < 36 or 60 <= i < 66  # noqa: E731
    out, _ = run(lambda i: [signer] + ([] if lost(i) else [(wave_x(i), 240, 50)]), 90)
    assert not any(hs and abs(hs[0].palm_width - 45) < 3 for i, hs in enumerate(out) if i >= 10)
    assert all(hs[0].is_open and abs(hs[0].palm_width - 50) < 3 for i, hs in enumerate(out[10:], 10)
               if not lost(i) and hs)


def test_a_lost_hand_that_read_small_just_before_keeps_its_size_against_others():
    # a blurred dim hand reads 20 % small in its last run before it is lost: a signer's open hand
    # (coming in later, a secondary) 1.28x that reading but no larger than the hand was is not
    # promoted in its place
    signer = [(120, 400, 51)]
    lost = lambda i: 30 <= i < 36  # noqa: E731
    visitor = lambda i: [] if lost(i) else [(wave_x(i), 240, 40 if i == 29 else 50)]  # noqa: E731
    out, _ = run(lambda i: signer * (i >= 10) + visitor(i), 60)
    assert any(len(hs) == 2 for hs in out[10:30])  # the signer is tracked, as a secondary
    assert not any(hs and abs(hs[0].palm_width - 51) < 1 for hs in out)


def test_a_hand_found_behind_a_lost_sweeping_hand_does_not_continue_it():
    # the waving hand, lost as it swings right, and a new open hand of its size found behind it
    # (1.25 palm widths back, 0.75 down): that is another hand, not promoted while it is looked for
    def scene(i):
        other = [(454, 270, 38)] if i >= 31 else []
        return other + ([] if 30 <= i < 38 else [(330 + 6 * i if i < 30 else 510 + 6 * (i - 30), 240, 40)])
    out, _ = run(scene, 50)
    assert any(len(hs) and abs(hs[-1].palm_center_px[1] - 270) < 3 for hs in out[31:])  # it is found
    assert all(not hs or abs(hs[0].palm_center_px[1] - 240) < 3 for hs in out[30:38])


def test_a_lost_hand_moving_up_or_down_is_waited_for_a_tenth_of_a_second_only():
    # a signer's larger hand, the primary, moves down fast and is lost: it was not sweeping
    # sideways nor growing (what the interaction waits half a second for), so the visitor's
    # smaller open hand, tracked as a secondary, takes its place after 0.1 s
    def scene(i):
        signer = [(560, 200 + 12 * i, 45)] if i < 30 else []
        return signer + [(400, 240, 32)]
    out, _ = run(scene, 45)
    assert all(hs and abs(hs[0].palm_width - 32) < 2 for hs in out[35:])


def run_timed(scene, seconds, fps):
    """The tracker fed `scene(t)` at `fps` for `seconds`: [(t, hands)]."""
    models = FakeModels(scene)
    models.stamped = False  # (scene(t): no look back into earlier frames is tested here)
    tr = ScheduledTracker(models=models)
    out = []
    for i in range(round(seconds * fps)):
        models.frame = t = i / fps
        out.append((t, tr.observe_image(np.zeros((480, 640, 3), np.uint8), t)))
    return out


def taken_over(out, size, after):
    """The first time after `after` from which a hand of `size` is the primary in every frame."""
    ts = [t for t, hs in out if t >= after and not (hs and abs(hs[0].palm_width - size) < 2)]
    return max(ts, default=after - 1.0) + min(t2 - t1 for (t1, _), (t2, _) in zip(out, out[1:], strict=False))


@pytest.mark.parametrize("fps", [15.0, 30.0, 60.0])
def test_the_waits_for_a_lost_hand_last_as_long_at_any_frame_rate(fps):
    # a hand moving sideways at 2 palm widths per second (1 over the last 0.5 s), lost at 1 s: a
    # smaller secondary takes its place 0.5 s later, whatever the frame rate ...
    def sweeping(t):
        return [(120, 400, 50)] + ([(200 + 160 * t, 240, 80)] if t < 1.0 else [])
    delay = taken_over(run_timed(sweeping, 2.0, fps), 50, 1.0) - 1.0
    assert 0.5 <= delay <= 0.5 + 1.5 / fps + 1e-9
    # ... and 0.1 s after one moving down (not sweeping as the interaction means it)
    def falling(t):
        return [(400, 240, 32)] + ([(560, 200 + 360 * t, 45)] if t < 1.0 else [])
    delay = taken_over(run_timed(falling, 1.6, fps), 32, 1.0) - 1.0
    assert 0.1 <= delay <= 0.1 + 1.5 / fps + 1e-9


class Creeping(FakeModels):
    """The detector's squares say half the hand's size, and the landmark model reads at most 1.1x
    the palm its square stands for: a still hand's landmarks creep up to its size run by run."""

    def detect(self, rgb):
        return [Square(r.x_center, r.y_center, 0.5 * r.width, 0.5 * r.height) for r in super().detect(rgb)]

    def landmarks(self, rgb, roi, size):
        h, nxt = super().landmarks(rgb, roi, size)
        if h is None:
            return h, nxt
        pw = min(h.palm_width, 1.1 * roi.width * size[0] / 3.5)
        x, y = h.palm_center_px
        return hand(x, y, pw), Square(roi.x_center, roi.y_center, 3.5 * pw / 640, 3.5 * pw / 480)


def test_landmarks_creeping_up_to_a_hands_size_are_re_run_and_flagged():
    models = Creeping(lambda i: [(320, 240, 60)])
    tr = ScheduledTracker(models=models)
    out = []
    for i in range(12):
        models.frame = i
        out.append(tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0)[0])
    assert out[0].palm_width < 0.8 * 60 and not out[0].settled  # a fresh reading that never held
    flagged = [i for i, h in enumerate(out) if h.creeping]
    assert flagged and flagged[0] == 1  # the next run grew, and grew again on its own square
    assert all(abs(h.palm_width - 60) < 3 for h in out[flagged[-1] + 1:])  # within 5 % of its size
    assert not any(h.creeping for h in out[flagged[-1] + 1:])
    # a hand growing in the picture (a push, 5 % a frame) reads the same again: never flagged,
    # one landmark run a frame more while it grows
    out, calls = run(lambda i: [(320, 240, 50 * 1.05 ** max(0, i - 10))], 25)
    assert not any(h.creeping for hs in out for h in hs)
    assert abs(out[-1][0].palm_width - 50 * 1.05 ** 14) < 1


class Tight(Hidden):
    """... and the landmark model finds a hand only in a square at least 3.4 of its palm widths
    wide: a hand that grew while it was lost no longer fits its last square."""

    def landmarks(self, rgb, roi, size):
        h, nxt = super().landmarks(rgb, roi, size)
        if h is not None and roi.width * size[0] < 3.4 * h.palm_width:
            return None, None
        return h, nxt


@pytest.mark.parametrize("scale, found", [(None, True), (1.0, False)])
def test_a_pushing_hand_lost_in_its_blur_is_looked_for_in_a_larger_square(scale, found):
    # a dim push (40 -> 64 px over frames 10-40): lost to both models in frames 20-26, missed by
    # the detector until frame 40; found again, by the default, in its last square enlarged (the
    # square as it was is too small for the hand it has grown to)
    pw = lambda i: 40.0 * 1.6 ** float(np.clip((i - 10) / 30.0, 0.0, 1.0))  # noqa: E731
    models = Tight(lambda i: [(320, 240, pw(i))], hidden=lambda i: 20 <= i < 40, lost=lambda i: 20 <= i < 27)
    kw = {} if scale is None else {"seek_scale": scale}
    tr = ScheduledTracker(models=models, **kw)
    seen = []
    for i in range(45):
        models.frame = i
        if tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0):
            seen.append(i)
    assert all(i in seen for i in range(10, 20))
    assert any(27 <= i < 33 for i in seen) == found


class SmallSquare(FakeModels):
    """The detector gives the large hand (palm over 60 px) a square of 2.1 palm widths instead of
    3.5, and the landmark model finds a hand only in a square at least 3 of its palm widths wide
    (dim5_06: a 72 px dim palm given 147-152 px squares, on which the model found no hand)."""

    def detect(self, rgb):
        out = super().detect(rgb)
        for sq in out:
            if sq.width * rgb.shape[1] > 3.5 * 60:
                sq.width, sq.height = sq.width * 2.1 / 3.5, sq.height * 2.1 / 3.5
        return out

    def landmarks(self, rgb, roi, size):
        h, nxt = super().landmarks(rgb, roi, size)
        if h is not None and roi.width * size[0] < 3.0 * h.palm_width:
            return None, None
        return h, nxt


@pytest.mark.parametrize("signer", [True, False])
@pytest.mark.parametrize("scale, found", [(None, True), (1.0, False)])
def test_a_detection_whose_square_gives_no_hand_is_tried_again_enlarged(signer, found, scale):
    # a still 72 px visitor's hand, with or without a signer's 30 px hand tracked: found on the
    # enlarged square within two of the detector's turns and then the primary; with the retry off
    # (scale 1.0) never tracked, as the early pushes of dim5_06 were not until mid-push
    scene = lambda i: [(200, 300, 72)] + ([(450, 420, 30)] if signer else [])  # noqa: E731
    models = SmallSquare(scene)
    tr = ScheduledTracker(models=models, **({} if scale is None else {"retry_scale": scale}))
    out = []
    for i in range(30):
        models.frame = i
        out.append(tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0))
    big = [i for i, hs in enumerate(out) if hs and abs(hs[0].palm_width - 72) < 3]
    if not found:
        assert big == []
        return
    assert big and big[0] <= 7
    assert big == list(range(big[0], 30))  # the primary from then on, every frame
    assert all(h.settled for h in out[big[0]][:1])  # its size held on its own square


class MissesFirstRun(FakeModels):
    """The landmark model finds no hand on the detector's own squares (3.5 palm widths, the usual
    size), only on larger ones: a hand missed for another reason than its square's size."""

    def landmarks(self, rgb, roi, size):
        h, nxt = super().landmarks(rgb, roi, size)
        if h is not None and roi.width * size[0] < 4.0 * h.palm_width:
            return None, None
        return h, nxt


def test_a_hand_its_square_was_not_too_small_for_is_not_taken_from_the_enlarged_square():
    # the retry is for a square too small for its hand (under 2.9 palm widths); a hand found on
    # the enlarged square that its own square fitted is not taken (on the dim tuning visits such
    # hands were blurred ones lost mid-swing, found again at a made-up size: false pushes)
    models = MissesFirstRun(lambda i: [(320, 240, 60)])
    tr = ScheduledTracker(models=models)
    for i in range(15):
        models.frame = i
        assert tr.observe_image(np.full((480, 640, 3), i % 250, np.uint8), i / 30.0) == []


def _push_pw(i):
    """A palm of 50 px that grows to 85 px over frames 9-24 (a push)."""
    return 50.0 + 35.0 * min(max((i - 9) / 15.0, 0.0), 1.0)


def test_a_hand_the_detector_finds_late_is_read_in_the_frames_before():
    # the detector misses the pushing hand until frame 18 (a dark picture); once found, the
    # landmark model reads it in every third frame before, back to 0.5 s, oldest first
    out, _ = run(lambda i: [(320, 240, _push_pw(i), True, i < 18)], 30)
    first = next(i for i, hs in enumerate(out) if hs)
    assert first == 18
    before = out[18][0].before
    assert [round(t * 30) for t, *_ in before] == [3, 6, 9, 12, 15]
    assert [round(pw) for _, pw, *_ in before] == [round(_push_pw(i)) for i in (3, 6, 9, 12, 15)]
    assert all(not hs[0].before for hs in out[19:])  # only the first sighting carries them


def test_the_look_back_ends_where_the_hand_was_not_yet_there():
    out, _ = run(lambda i: [(320, 240, 60, True, i < 18)] if i >= 10 else [], 30)
    assert [round(t * 30) for t, *_ in out[18][0].before] == [12, 15]


def test_no_look_back_for_a_hand_too_small_to_be_followed_or_when_off():
    visitor = (320, 240, 80)
    out, _ = run(lambda i: [visitor] + ([(120, 240, 40, True, i < 12)] if i >= 3 else []), 30)
    assert all(not h.before for hs in out for h in hs if abs(h.palm_width - 40) < 3)
    out, _ = run(lambda i: [(320, 240, _push_pw(i), True, i < 18)], 30, look_back=0.0)
    assert out[18] and not out[18][0].before


def test_a_large_hand_found_beside_a_small_one_just_lost_is_still_looked_back_for():
    # a signer's 30 px hand, lost at frame 17, lay within a palm width of a visitor's pushing
    # hand (hidden from the detector until frame 18, a 140 px palm): another hand, so the look
    # back runs
    signer = lambda i: [(430, 240, 30)] if i < 17 else []  # noqa: E731
    out, _ = run(lambda i: [(320, 240, 2 * _push_pw(i), True, i < 18)] + signer(i), 30)
    big = next(h for hs in out for h in hs if h.palm_width > 90)  # its first sighting
    assert len(big.before) == 5
