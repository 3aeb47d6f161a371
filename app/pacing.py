"""Frame pacing: frame intervals from source timestamps, and the slow-motion factor.

Pure Python. The Pacer has no clock of its own: the loop hands in timestamps and measured costs,
so the arithmetic is testable and a file source replays the same way every time. The waits
(`DueClock`, `Ticker`) take the clock and sleep they are given, so tests run on a manual clock.

- The frame interval is the difference of the source's timestamps (never the wall clock).
  A first frame, a timestamp that goes backwards (a camera reopened) or a gap longer than
  `max_gap` counts as one nominal frame (1 / fps).
- Frames the source skipped (a camera delivering only its newest frame) show up as a longer
  interval; they are counted as dropped.
- Slow motion: the simulation advances `factor * interval` per frame. With `fixed` set the
  factor is that number (file sources: deterministic). Otherwise it follows the measured
  costs: the simulation takes `rate` wall seconds per simulated second, everything else in the
  loop takes `other` seconds a frame, and the frame budget is 1 / fps, so
  factor = (budget - other) / (rate * budget), capped at 1 (never faster than real time).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class Pacer:
    fps: float
    fixed: float | None = None  # a fixed slow-motion factor; None = measured
    min_factor: float = 0.1
    headroom: float = 0.9  # aim at this fraction of the frame budget
    smoothing: float = 0.3  # weight of the newest measurement in the running means
    step: float = 0.05  # the factor moves in steps of this size (a steady HUD, steady physics)
    max_gap: float = 1.0

    def __post_init__(self) -> None:
        if not self.fps > 0:
            raise ValueError(f"fps must be > 0, got {self.fps!r}")
        self.factor = 1.0 if self.fixed is None else float(self.fixed)
        self.dropped = 0
        self.frames = 0
        self._t_prev: float | None = None
        self._rate: float | None = None  # wall s per simulated s
        self._other: float | None = None  # wall s per frame outside the simulation

    @property
    def budget(self) -> float:
        return 1.0 / self.fps

    def interval(self, t: float) -> float:
        """Source seconds since the previous frame; counts the frames skipped in between."""
        nominal = self.budget
        prev, self._t_prev = self._t_prev, t
        self.frames += 1
        if prev is None:
            return nominal
        dt = t - prev
        if dt <= 0.0 or dt > self.max_gap:
            return nominal
        skipped = int(round(dt / nominal)) - 1
        if skipped > 0:
            self.dropped += skipped
        return dt

    def sim_interval(self, interval: float) -> float:
        return interval * self.factor

    def observe(self, sim_wall: float, sim_interval: float, frame_wall: float) -> float:
        """Feed one frame's costs (wall seconds); returns the factor for the next frame."""
        if self.fixed is not None or sim_interval <= 0.0:
            return self.factor
        a = self.smoothing
        rate = sim_wall / sim_interval
        other = max(frame_wall - sim_wall, 0.0)
        self._rate = rate if self._rate is None else (1 - a) * self._rate + a * rate
        self._other = other if self._other is None else (1 - a) * self._other + a * other
        self.factor = self.target_factor()
        return self.factor

    def target_factor(self) -> float:
        if self._rate is None or self._rate <= 0.0:
            return 1.0
        spare = self.budget * self.headroom - (self._other or 0.0)
        f = spare / (self._rate * self.budget)
        f = max(self.min_factor, min(1.0, f))
        # Quantise downwards so small jitter does not move the factor every frame.
        q = max(self.min_factor, int(f / self.step + 1e-9) * self.step)
        return round(min(1.0, q), 6)

    @property
    def measured(self) -> dict:
        return {"sim_wall_per_sim_s": self._rate, "other_wall_s": self._other}


class DueClock:
    """Maps source times onto the wall clock: the first source time given is "now", and a later
    source time t is due (t - t_first) wall seconds after it."""

    def __init__(self, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self._clock, self._sleep = clock, sleep
        self._t0: float | None = None
        self._wall0 = 0.0

    def due(self, t_src: float) -> float:
        """The wall time at which source time t_src is due (the first call anchors the mapping)."""
        if self._t0 is None:
            self._t0, self._wall0 = t_src, self._clock()
        return self._wall0 + (t_src - self._t0)

    def overdue(self, t_src: float) -> bool:
        return self.due(t_src) <= self._clock()

    def wait(self, t_src: float) -> float:
        """Sleep until t_src is due; returns the seconds slept."""
        left = self.due(t_src) - self._clock()
        if left > 0:
            self._sleep(left)
            return left
        return 0.0


class Ticker:
    """Ticks at a fixed rate on the wall clock (frames made while no camera delivers any).
    A tick that is more than one period late starts the count afresh instead of bursting."""

    def __init__(self, fps: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.period = 1.0 / fps
        self._clock, self._sleep = clock, sleep
        self._next = clock()

    def restart(self) -> None:
        self._next = self._clock()

    def wait(self) -> float:
        """Sleep until the next tick; returns the time then."""
        self._next += self.period
        now = self._clock()
        if self._next > now:
            self._sleep(self._next - now)
        elif now - self._next > self.period:
            self._next = now
        return self._clock()
