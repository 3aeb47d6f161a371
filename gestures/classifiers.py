"""Wave and push classifiers on filtered palm time series (numpy only, no MediaPipe)."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from gestures.config import DEFAULT, GestureConfig
from gestures.filters import OneEuroFilter
from gestures.types import PALM, TIPS, WRIST, HandObservation

# A wave may translate the whole hand, pivot it about the wrist (the fingertips sweep) or about the
# palm (the wrist sweeps, as in the shared derived clip); each of these points gets a detector.
WAVE_POINTS = ("palm", "wrist", "tips")


def longer(gap: float, limit: float, frame_dt: float = 0.0) -> bool:
    """Whether a gap between two sightings is longer than `limit`, with half a frame of
    tolerance: a limit on a frame boundary (0.1 s is three frame steps at 30 fps) otherwise held
    2 or 3 frames depending on the absolute time stamps ((i + 3) / 30 - i / 30 is above 0.1 for
    some i, not for others), so a replay shifted in time could give other events."""
    return gap > limit + 0.5 * frame_dt


class FramePeriod:
    """The frame period of a stream of time stamps: the median of its last `n` steps (0 until
    one is seen; a step over a tracking gap among them does not move it)."""

    def __init__(self, n: int = 15) -> None:
        self._steps: deque[float] = deque(maxlen=n)
        self._last: float | None = None
        self.dt = 0.0

    def update(self, t: float) -> float:
        """Feed one time stamp; returns the period so far (s)."""
        if self._last is not None and t > self._last:
            self._steps.append(t - self._last)
            self.dt = sorted(self._steps)[len(self._steps) // 2]
        self._last = t
        return self.dt


@dataclass
class Sample:
    """Filtered signals of one hand at time t; positions in pixels, pw = palm width in pixels."""

    t: float
    x: float  # palm centre
    y: float
    pw: float
    open: bool
    wrist: tuple[float, float] = (0.0, 0.0)
    tips: tuple[float, float] = (0.0, 0.0)  # mean of the four long fingertips
    inside: bool = True  # the palm lies inside the image (its size is measured, not guessed)
    settled: bool = False  # a fresh detection's size re-measured until it held (HandObservation.settled)
    creep_pw: float = 0.0  # the raw palm width of a creeping reading (HandObservation.creeping; 0: none)
    shape: float = 0.0  # the raw palm proportions (HandObservation.palm_shape; 0: not known)
    before: tuple = ()  # the tracker's look-back readings (HandObservation.before)
    looked_back: bool = False  # this sample is one of them (raw, read in a frame before the track)

    def point(self, name: str) -> tuple[float, float]:
        return (self.x, self.y) if name == "palm" else getattr(self, name)


class WaveDetector:
    """Counts direction reversals of one hand point's x with hysteresis of wave_min_swing palm widths."""

    def __init__(self, cfg: GestureConfig = DEFAULT, point: str = "palm") -> None:
        self.cfg = cfg
        self.point = point
        self.reset()

    def reset(self) -> None:
        self._dir = 0
        self._lo: Sample | None = None  # running min / max before the first direction is known
        self._hi: Sample | None = None
        self._ext: Sample | None = None  # current turning-point candidate
        self._turns: list[Sample] = []  # confirmed turning points of the current run
        self._last_turn = -math.inf  # the latest confirmed turn, kept when a run restarts
        self._samples: deque[Sample] = deque()
        self._prev_t = -math.inf
        self._ext_gap_end: float | None = None  # the extreme was the last sample before a gap ending here
        self._ext_gap_before = 0.0  # how long the hand was lost just before the extreme was seen
        self._frame_dt = 0.0  # the frame period (half of it is the gap tests' tolerance)

    @property
    def samples(self) -> deque[Sample]:
        """This point's samples of the last wave_window_s + 1 s."""
        return self._samples

    @property
    def last_turn(self) -> float:
        """The latest confirmed turning point (a waving episode lasts while they come)."""
        return self._last_turn

    def clear(self) -> None:
        """Forgets the turning points seen so far (a new run must start from scratch)."""
        self._turns.clear()
        self._last_turn = -math.inf

    def update(self, s: Sample, frame_dt: float = 0.0) -> bool:
        """Feed one sample; True while the recent turning points make a wave. `frame_dt`: the
        frame period, half of which the gap tests allow for rounding."""
        cfg = self.cfg
        self._frame_dt = frame_dt
        x, y = s.point(self.point)
        s = Sample(s.t, x, y, s.pw, s.open)
        self._samples.append(s)
        while self._samples and self._samples[0].t < s.t - cfg.wave_window_s - 1.0:
            self._samples.popleft()
        swing = cfg.wave_min_swing * s.pw
        prev_t, self._prev_t = self._prev_t, s.t
        if self._ext is not None and self._ext.t == prev_t and longer(s.t - prev_t, cfg.reacquire_gap_s,
                                                                       frame_dt):
            self._ext_gap_end = s.t  # lost right after the extreme: the real turn lies in the gap
        gap_before = s.t - prev_t
        if self._dir == 0:
            if self._lo is None or s.x < self._lo.x:
                self._lo = s
            if self._hi is None or s.x > self._hi.x:
                self._hi = s
            if s.x - self._lo.x >= swing:
                self._dir = 1
            elif self._hi.x - s.x >= swing:
                self._dir = -1
            if self._dir:  # the first extreme: tested as a single sighting as every other one is
                self._ext, self._ext_gap_end, self._ext_gap_before = s, None, gap_before
        elif self._dir * (s.x - self._ext.x) > 0:
            self._ext, self._ext_gap_end, self._ext_gap_before = s, None, gap_before
        elif self._dir * (self._ext.x - s.x) >= swing:
            p = self._ext
            if self._isolated():
                # a turn seen in one frame between two losses is no turn: a hand is slowest, so
                # longest in sight, where it turns (a dim wave is seen mostly there), while a
                # hand found now and then by fresh detections jumps by up to a palm width from
                # one sighting to the next (a signer's 28 px hand, dim asl_book)
                self._turns.clear()  # the run restarts; a waving episode under way goes on
            else:
                if self._ext_gap_end is not None:  # halfway through the gap, not at its last sighting
                    p = Sample(0.5 * (p.t + self._ext_gap_end), p.x, p.y, p.pw, p.open)
                self._turn(p)
            self._dir, self._ext, self._ext_gap_end, self._ext_gap_before = -self._dir, s, None, gap_before
        return self._recognised(s.t)

    def _isolated(self) -> bool:
        """Whether the current extreme was a single sighting, the hand lost before and after it."""
        gap = self.cfg.reacquire_gap_s
        return self._ext_gap_end is not None and longer(self._ext_gap_before, gap, self._frame_dt)

    def _turn(self, p: Sample) -> None:
        cfg = self.cfg
        if self._turns:
            half = p.t - self._turns[-1].t
            if not (0.5 / cfg.wave_max_hz <= half <= 0.5 / cfg.wave_min_hz):
                self._turns.clear()  # too slow or too fast: a new run starts here
        self._turns.append(p)
        self._last_turn = p.t

    def _recognised(self, t: float) -> bool:
        cfg = self.cfg
        turns = [p for p in self._turns if p.t >= t - cfg.wave_window_s]
        if len(turns) < cfg.wave_min_reversals or self._ext is None:
            return False
        # the swings between turning points, and the one under way (to the current extreme): a wave
        # is seen as soon as its last swing has come most of the way, without waiting for it to turn
        xs_turn = [p.x for p in turns] + [self._ext.x]
        swings = np.abs(np.diff(xs_turn))
        if len(swings) < 2 or swings[-1] < cfg.wave_last_swing * float(np.median(swings[:-1])):
            return False
        if swings.min() < cfg.wave_swing_ratio * swings.max():
            return False  # one big sweep with small wiggles is not a wave
        span = [s for s in self._samples if s.t >= turns[0].t]
        xs = np.array([s.x for s in span])
        ys = np.array([s.y for s in span])
        if np.ptp(ys) > cfg.wave_max_vertical_ratio * np.ptp(xs):
            return False
        return float(np.mean([s.open for s in span])) >= cfg.wave_min_open_fraction


@dataclass
class _Settle:
    """The settle window of one (re)detection: until `end` its sizes count as the largest seen
    there (`seen`), but never as more than `cap` (the first size / (1 - push_fresh_shrink))."""

    end: float
    cap: float
    seen: float = 0.0


class PushDetector:
    """Palm width growth over a short window with little lateral motion; fires once, then re-arms."""

    def __init__(self, cfg: GestureConfig = DEFAULT) -> None:
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        self._samples: deque[tuple[Sample, _Settle, bool]] = deque()  # sample, its settle window, smeared
        self._fast_at = -math.inf  # the last sample of a fast sideways motion
        self._start: float | None = None
        self._settle: _Settle | None = None  # the settle window of the latest (re)detection
        self._creeps: deque[tuple[float, float]] = deque()  # (t, raw palm width) of creeping readings
        self.armed = True
        self._slow_since: float | None = None

    def update(self, s: Sample) -> bool:
        cfg = self.cfg
        if self._start is None:
            # the true size at the detection is at most the first size / (1 - push_fresh_shrink),
            # or / (1 - push_settled_shrink) for one the tracker re-measured until it held
            shrink = cfg.push_settled_shrink if s.settled else cfg.push_fresh_shrink
            self._start, cap = s.t, s.pw / (1.0 - shrink)
            w = self._settle
            if self._samples and w is not None and self._samples[-1][0].t < w.end:
                # lost inside a settle window: that window goes on over the new detection (the
                # sizes before the loss had not settled: dim1_15 was found at 0.73x its size,
                # lost after 0.2 s, found again at its size, which read as a push)
                w.end, w.cap = s.t + cfg.push_settle_s, max(w.cap, cap)
            else:
                self._settle = _Settle(s.t + cfg.push_settle_s, cap)
            if s.before and not self._samples:
                self._look_back(s)
        fresh = s.t < self._settle.end
        if fresh:
            self._settle.seen = max(self._settle.seen, s.pw)
        smeared = self._smeared(s)
        self._samples.append((s, self._settle, smeared))
        if s.creep_pw > 0.0:
            self._creeps.append((s.t, s.creep_pw))
        keep = max(cfg.push_window_s, 0.2)
        while self._samples and self._samples[0][0].t < s.t - keep:
            self._samples.popleft()
        while self._creeps and self._creeps[0][0] < s.t - keep:
            self._creeps.popleft()
        if not self.armed:
            self._rearm(s)
            return False
        if not s.open or not s.inside:
            return False
        if s.creep_pw > 0.0:  # the landmarks are still growing to the hand's size: no push
            return False
        if smeared:
            # a push comes closer, not sideways: a size that jumps while the hand sweeps is the
            # landmarks catching up (a small first detection snapping to the hand's size in a
            # wave's swing, which came back over its start: near4_13 with the scheduled tracker)
            return False
        base, base_pw = self._base(s)
        young = fresh or s.t - self._start < cfg.push_min_track_s
        if young and not (base is not None and base.looked_back):
            # (growth from a reading of the frames before the track is no detection's size jump)
            return False
        if base is None or not base.inside or base_pw <= 0 or s.pw / base_pw < cfg.push_min_growth:
            return False
        if math.hypot(s.x - base.x, s.y - base.y) > cfg.push_max_lateral * base_pw:
            return False
        span = [p for p, _, _ in self._samples if p.t >= base.t]
        if float(np.mean([p.open for p in span])) < cfg.push_min_open_fraction:
            return False
        self.armed = False
        self._slow_since = None
        return True

    def _base(self, now: Sample) -> tuple[Sample | None, float]:
        """The smallest size of the window to grow from. The first landmarks of a fresh detection
        come out up to push_fresh_shrink small, so every sample of the settle window counts as the
        largest size seen there, or as the most the first size can stand for, whichever is less:
        the detector's own size jump never looks like a push, and a push that starts as the hand
        appears still grows against (at most) its true size. Each (re)detection has its own
        settle window: the sizes from before a bridged loss keep theirs. A size measured while
        the hand moved fast sideways is no base: a long exposure smears the moving hand and its
        landmarks come out up to 40 % small, and the true size once it slows read as a push
        (dim tuning: a wave's fast swing, a swipe that stopped). No size counts as less than a
        creeping reading after it (HandObservation.creeping: the landmarks were still growing to
        the hand's size, so every size read before was small; dim6_02: a still hand read at 46 px
        for a second crept to its 62 px). Nor does a size whose palm proportions are off now's, the
        sample the push would fire on (_same_shape)."""
        best, best_pw = None, math.inf
        for p, w, smeared in self._samples:
            if not self._same_shape(p, now):
                continue
            if p.looked_back and math.hypot(now.x - p.x, now.y - p.y) > self.cfg.push_max_lateral * p.pw:
                continue  # (the hand rising into view: no base for a push made where it is now)
            if p.t < w.end:
                pw = min(w.seen, w.cap)
            elif smeared:
                continue
            else:
                pw = p.pw
            pw = max([pw] + [c for t, c in self._creeps if t >= p.t])
            if pw < best_pw:
                best, best_pw = p, pw
        return best, best_pw

    def _look_back(self, s: Sample) -> None:
        """The tracker's readings of the hand in the frames before it was found (HandObservation.
        before) start its size history: each its own size (re-measured until two runs agreed), no
        settle window, smeared if the hand moved faster than push_base_max_speed (in any
        direction) to the next reading; the track counts as begun at the oldest."""
        none = _Settle(-math.inf, math.inf)
        seen = [Sample(t, x, y, pw, True, shape=shape, looked_back=True)
                for t, pw, shape, x, y in s.before if t < s.t and pw > 0]
        for p, q in zip(seen, seen[1:] + [s], strict=True):
            # one moving fast (to the next reading) is smeared: a hand rising into view reads small
            fast = math.hypot(q.x - p.x, q.y - p.y) > self.cfg.push_base_max_speed * p.pw * (q.t - p.t)
            self._samples.append((p, none, fast))
        if self._samples:
            self._start = min(self._start, self._samples[0][0].t)

    def _same_shape(self, p: Sample, now: Sample) -> bool:
        """Whether p's palm proportions are within push_shape_tol of now's (either unknown: yes)."""
        if p.shape <= 0.0 or now.shape <= 0.0:
            return True
        return abs(math.log(p.shape / now.shape)) <= self.cfg.push_shape_tol

    def _smeared(self, s: Sample, span: float = 0.1) -> bool:
        """Whether s was measured while the hand moved sideways faster than push_base_max_speed
        (over the last `span` s), or within push_smear_hold_s after that: once a fast hand stops,
        MediaPipe's square and the landmarks on it take a few frames to grow back to its size
        (a swipe that stopped: 31 -> 41 px over 0.4 s at rest)."""
        old = next((q for q, _, _ in self._samples if q.t >= s.t - span), None)
        if old is not None and s.t > old.t:
            # sideways: the palm centre, or the fingertips of a hand waving about its wrist (its
            # palm moves little); a push moves the fingertips mostly up, away from the palm
            dx = max(abs(s.x - old.x), abs(s.tips[0] - old.tips[0]))
            if dx / (max(s.pw, 1e-6) * (s.t - old.t)) > self.cfg.push_base_max_speed:
                self._fast_at = s.t
        return s.t - self._fast_at <= self.cfg.push_smear_hold_s

    def reacquire(self) -> None:
        """The hand was missing for a while: its size history starts again (armed state kept)."""
        self._samples.clear()
        self._creeps.clear()
        self._start = None
        self._slow_since = None

    def bridge(self) -> None:
        """The hand was lost for a frame or two (a pushing hand smeared by a long exposure) and
        found again: MediaPipe detects it afresh, so the next sizes get a settle window of their
        own (or the one under way goes on) and no push fires until the new track is
        push_min_track_s old, but the settled sizes from before the loss stay the base to grow
        from. (Restarting there missed pushes whose hand
        was lost mid-push: dim1_15, 39 -> 48 px before one lost frame, 70 px after it.)"""
        self._start = None
        self._slow_since = None

    def size_rate(self, span: float = 0.1) -> float:
        """d log(palm width) / dt over the last `span` seconds of the filtered sizes (1/s)."""
        if not self._samples:
            return 0.0
        last = self._samples[-1][0]
        old = next((p for p, _, _ in self._samples if p.t >= last.t - span), last)
        return math.log(last.pw / old.pw) / (last.t - old.t) if last.t > old.t else 0.0

    def _rearm(self, s: Sample) -> None:
        cfg = self.cfg
        old = next((p for p, _, _ in self._samples if p.t >= s.t - 0.2), None)
        dt = s.t - old.t if old is not None else 0.0
        if dt <= 0.05:
            return
        rate = abs(math.log(s.pw / old.pw)) / dt
        speed = math.hypot(s.x - old.x, s.y - old.y) / (s.pw * dt)
        if rate < cfg.push_rearm_rate and speed < cfg.push_rearm_speed:
            if self._slow_since is None:
                self._slow_since = s.t
            if s.t - self._slow_since >= cfg.push_rearm_s:
                self.armed = True
                self._samples.clear()
                self._creeps.clear()
                self._start = s.t - max(cfg.push_settle_s, cfg.push_min_track_s)  # tracked all along
                self._settle = _Settle(self._start + cfg.push_settle_s, s.pw)
                self._samples.append((s, self._settle, False))
        else:
            self._slow_since = None


class GestureClassifier:
    """One followed hand: One Euro filtering of its palm signals, then both detectors."""

    def __init__(self, cfg: GestureConfig = DEFAULT) -> None:
        self.cfg = cfg
        self.waves = [WaveDetector(cfg, p) for p in WAVE_POINTS]
        self.push = PushDetector(cfg)
        self._f = {k: OneEuroFilter(cfg.filter_min_cutoff, cfg.filter_beta, cfg.filter_d_cutoff)
                   for k in ("palm", "wrist", "tips", "width")}
        self._last_t: float | None = None
        self.last: Sample | None = None
        self.waving = False
        self._episode_turn = -math.inf  # the last reversal of a waving episode carried over
        self._period = FramePeriod()  # of this hand's samples, when the caller gives none

    def reset(self) -> None:
        for w in self.waves:
            w.reset()
        self.push.reset()
        for f in self._f.values():
            f.reset()
        self._last_t = None
        self.last = None
        self.waving = False
        self._episode_turn = -math.inf

    def carry_episode(self, other: GestureClassifier) -> None:
        """Takes over `other`'s waving episode (after reset, for a hand that replaces the one
        `other` followed): a wave that goes on while tracking hops between hands is one wave."""
        if other.waving:
            self.waving = True
            self._episode_turn = max(self._episode_turn, other._episode_end())

    def _episode_end(self) -> float:
        """The latest turn of the waving episode (an episode ends wave_end_s after it)."""
        return max([wd.last_turn for wd in self.waves] + [self._episode_turn])

    def sideways(self, span: float) -> float:
        """How far the filtered palm centre ranged sideways over the last `span` s (palm widths)."""
        if self.last is None:
            return 0.0
        xs = [p.x for p in self.waves[0].samples if p.t >= self.last.t - span]
        return (max(xs) - min(xs)) / max(self.last.pw, 1e-6) if xs else 0.0

    def update(self, t: float, hand: HandObservation, missed: bool = False,
               frame_dt: float | None = None) -> list[str]:
        """Feed the followed hand at time t; returns the gestures recognised now. `missed`: the
        hand was not seen in at least one frame since the last call (the caller sees frames);
        `frame_dt`: the frame period (the caller sees frames; else taken from these calls)."""
        if self._last_t is not None and t <= self._last_t:
            return []
        own = self._period.update(t)
        fdt = own if frame_dt is None else frame_dt
        gap = 0.0 if self._last_t is None else t - self._last_t
        if longer(gap, self.cfg.max_gap_s, fdt):
            # lost too long to bridge: filters and histories restart, but a waving episode under
            # way, lost for no longer than wave_end_s, goes on for wave_end_s from here (its
            # turns while lost were not seen; the restarted detectors need a swing and a half to
            # confirm one: a dim wave lost for 0.7 s and waved on had counted twice)
            carry = self.waving and gap <= self.cfg.wave_end_s
            self.reset()
            if carry:
                self.waving, self._episode_turn = True, t
        elif longer(gap, self.cfg.reacquire_gap_s, fdt):
            # a short loss (a fast hand blurred in dim light): the wave carries on across it; the
            # push restarts its size history (what the hand did while lost is not known)
            self.push.reacquire()
        elif missed and self._last_t is not None:
            # lost for a frame or two: MediaPipe detects the hand afresh (up to 25 % small), so
            # the push gives the new sizes a settle window but keeps the sizes from before
            self.push.bridge()
        self._last_t = t
        pw_raw = max(hand.palm_width, 1e-6)
        pw = math.exp(float(self._f["width"](t, math.log(pw_raw))))
        px = hand.pixels
        c = self._f["palm"](t, hand.palm_center_px, scale=pw)
        w = self._f["wrist"](t, px[WRIST], scale=pw)
        f = self._f["tips"](t, px[list(TIPS)].mean(axis=0), scale=pw)
        m = self.cfg.edge_margin
        palm = hand.landmarks[list(PALM), :2]
        inside = bool(((palm >= m) & (palm <= 1.0 - m)).all())
        s = Sample(t, float(c[0]), float(c[1]), pw, hand.is_open,
                   wrist=(float(w[0]), float(w[1])), tips=(float(f[0]), float(f[1])), inside=inside,
                   settled=hand.settled, creep_pw=pw_raw if hand.creeping else 0.0, shape=hand.palm_shape,
                   before=hand.before)
        self.last = s
        out = []
        seen = [wd.update(s, fdt) for wd in self.waves]  # every detector sees every sample
        if self.waving:
            # one event per waving episode, whichever point saw it; it ends when the hand stops
            if t - self._episode_end() > self.cfg.wave_end_s:
                self.waving = False
                for wd in self.waves:
                    wd.clear()
        elif any(seen):
            self.waving = True
            out.append("wave")
        if self.push.update(s):
            out.append("push")
        return out
