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
        self._samples: deque[Sample] = deque()
        self._prev_t = -math.inf
        self._ext_gap_end: float | None = None  # the extreme was the last sample before a gap ending here

    @property
    def last_turn(self) -> float:
        return self._turns[-1].t if self._turns else -math.inf

    def clear(self) -> None:
        """Forgets the turning points seen so far (a new run must start from scratch)."""
        self._turns.clear()

    def update(self, s: Sample) -> bool:
        """Feed one sample; True while the recent turning points make a wave."""
        cfg = self.cfg
        x, y = s.point(self.point)
        s = Sample(s.t, x, y, s.pw, s.open)
        self._samples.append(s)
        while self._samples and self._samples[0].t < s.t - cfg.wave_window_s - 1.0:
            self._samples.popleft()
        swing = cfg.wave_min_swing * s.pw
        prev_t, self._prev_t = self._prev_t, s.t
        if self._ext is not None and self._ext.t == prev_t and s.t - prev_t > cfg.reacquire_gap_s:
            self._ext_gap_end = s.t  # lost right after the extreme: the real turn lies in the gap
        if self._dir == 0:
            if self._lo is None or s.x < self._lo.x:
                self._lo = s
            if self._hi is None or s.x > self._hi.x:
                self._hi = s
            if s.x - self._lo.x >= swing:
                self._dir, self._ext = 1, s
            elif self._hi.x - s.x >= swing:
                self._dir, self._ext = -1, s
        elif self._dir * (s.x - self._ext.x) > 0:
            self._ext, self._ext_gap_end = s, None
        elif self._dir * (self._ext.x - s.x) >= swing:
            p = self._ext
            if self._ext_gap_end is not None:  # halfway through the gap, not at its last sighting
                p = Sample(0.5 * (p.t + self._ext_gap_end), p.x, p.y, p.pw, p.open)
            self._turn(p)
            self._dir, self._ext, self._ext_gap_end = -self._dir, s, None
        return self._recognised(s.t)

    def _turn(self, p: Sample) -> None:
        cfg = self.cfg
        if self._turns:
            half = p.t - self._turns[-1].t
            if not (0.5 / cfg.wave_max_hz <= half <= 0.5 / cfg.wave_min_hz):
                self._turns.clear()  # too slow or too fast: a new run starts here
        self._turns.append(p)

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


class PushDetector:
    """Palm width growth over a short window with little lateral motion; fires once, then re-arms."""

    def __init__(self, cfg: GestureConfig = DEFAULT) -> None:
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        self._samples: deque[Sample] = deque()
        self._start: float | None = None
        self._fresh_max = 0.0  # the most the track's first size can stand for
        self._fresh_max_seen = 0.0  # the largest size seen in the settle window
        self.armed = True
        self._slow_since: float | None = None

    def update(self, s: Sample) -> bool:
        cfg = self.cfg
        if self._start is None:
            # the true size at the detection is at most the first size / (1 - push_fresh_shrink)
            self._start, self._fresh_max = s.t, s.pw / (1.0 - cfg.push_fresh_shrink)
            self._fresh_max_seen = 0.0
        fresh = s.t - self._start < cfg.push_settle_s
        if fresh:
            self._fresh_max_seen = max(self._fresh_max_seen, s.pw)
        self._samples.append(s)
        keep = max(cfg.push_window_s, 0.2)
        while self._samples and self._samples[0].t < s.t - keep:
            self._samples.popleft()
        if not self.armed:
            self._rearm(s)
            return False
        if fresh or s.t - self._start < cfg.push_min_track_s or not s.open or not s.inside:
            return False
        base, base_pw = self._base()
        if not base.inside or base_pw <= 0 or s.pw / base_pw < cfg.push_min_growth:
            return False
        if math.hypot(s.x - base.x, s.y - base.y) > cfg.push_max_lateral * base_pw:
            return False
        span = [p for p in self._samples if p.t >= base.t]
        if float(np.mean([p.open for p in span])) < cfg.push_min_open_fraction:
            return False
        self.armed = False
        self._slow_since = None
        return True

    def _base(self) -> tuple[Sample, float]:
        """The smallest size of the window to grow from. The first landmarks of a fresh detection
        come out up to push_fresh_shrink small, so every sample of the settle window counts as the
        largest size seen there, or as the most the first size can stand for, whichever is less:
        the detector's own size jump never looks like a push, and a push that starts as the hand
        appears still grows against (at most) its true size."""
        settle_end = self._start + self.cfg.push_settle_s
        fresh_pw = min(self._fresh_max_seen, self._fresh_max)
        best, best_pw = None, math.inf
        for p in self._samples:
            pw = fresh_pw if p.t < settle_end else p.pw
            if pw < best_pw:
                best, best_pw = p, pw
        return best, best_pw

    def reacquire(self) -> None:
        """The hand was missing for a moment: its size history starts again (armed state kept)."""
        self._samples.clear()
        self._start = None
        self._slow_since = None

    def _rearm(self, s: Sample) -> None:
        cfg = self.cfg
        old = next((p for p in self._samples if p.t >= s.t - 0.2), None)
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
                self._samples.append(s)
                self._start = s.t - max(cfg.push_settle_s, cfg.push_min_track_s)  # tracked all along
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
            self._episode_turn = max([self._episode_turn] + [wd.last_turn for wd in other.waves]
                                     + [other._episode_turn])

    def update(self, t: float, hand: HandObservation, missed: bool = False) -> list[str]:
        """Feed the followed hand at time t; returns the gestures recognised now. `missed`: the
        hand was not seen in at least one frame since the last call (the caller sees frames)."""
        if self._last_t is not None and t <= self._last_t:
            return []
        gap = 0.0 if self._last_t is None else t - self._last_t
        if gap > self.cfg.max_gap_s:
            self.reset()
        elif gap > self.cfg.reacquire_gap_s or (missed and self._last_t is not None):
            # a short loss (a fast hand blurred in dim light): the wave carries on across it; the
            # push restarts its size history, as the new detection's size is not to be trusted
            # (MediaPipe detects the hand afresh after even one lost frame, up to 25 % small)
            self.push.reacquire()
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
                   wrist=(float(w[0]), float(w[1])), tips=(float(f[0]), float(f[1])), inside=inside)
        self.last = s
        out = []
        seen = [wd.update(s) for wd in self.waves]  # every detector sees every sample
        if self.waving:
            # one event per waving episode, whichever point saw it; it ends when the hand stops
            if t - max([wd.last_turn for wd in self.waves] + [self._episode_turn]) > self.cfg.wave_end_s:
                self.waving = False
                for wd in self.waves:
                    wd.clear()
        elif any(seen):
            self.waving = True
            out.append("wave")
        if self.push.update(s):
            out.append("push")
        return out
