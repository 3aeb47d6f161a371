"""The interaction state machine (paper, section 5.3) and the hand -> container mapping.

IDLE --wave--> ENGAGED (the container follows the palm) --push--> RELEASED --(hold)--> IDLE.
Losing the hand for longer than lost_timeout_s also ends an engagement. Numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from confcheck import Table
from gestures import camera
from gestures.classifiers import FramePeriod, GestureClassifier, longer
from gestures.config import DEFAULT, GestureConfig
from gestures.types import Control, GestureEvent, HandObservation

IDLE, ENGAGED, RELEASED = "idle", "engaged", "released"


class MappingError(ValueError):
    """A bad [gestures] table; the message names the key as gestures.<key>."""


@dataclass(frozen=True)
class ControlMapping:
    """Maps the mirrored palm centre (selfie view) to a container target in scene units.

    The part of the image inside `active` (fraction of width and height, the same for both axes)
    spans x_range and y_range; outside it the target stays at the edge. Image up is scene up.
    z is fixed. The target moves at most max_speed (m/s), starting from `home` (default: bottom
    centre of the ranges) when an engagement begins, so a tracking jump never teleports it.
    force_gain (1/s) turns the hand's velocity in scene units into an acceleration for scenes driven by force.
    """

    x_range: tuple[float, float] = (-0.2, 0.2)
    y_range: tuple[float, float] = (0.0, 0.2)
    z: float = 0.0
    max_speed: float = 1.0
    force_gain: float = 0.0
    active: tuple[float, float] = (0.15, 0.85)
    home: tuple[float, float, float] | None = None

    @property
    def start(self) -> np.ndarray:
        """Where the target starts when an engagement begins (home, else bottom centre of the ranges)."""
        if self.home is not None:
            return np.array(self.home, dtype=np.float64)
        return np.array([0.5 * (self.x_range[0] + self.x_range[1]), self.y_range[0], self.z])

    @classmethod
    def from_dict(cls, d: dict | None) -> ControlMapping:
        """Builds a mapping from a scene's [gestures] table; unknown or bad keys raise MappingError."""
        if d is None:
            return cls()
        t = Table(d, "gestures", MappingError)
        t.known({f.name for f in fields(cls)} | set(camera.KEYS))
        try:
            camera.CameraSettings.from_dict(d)  # the camera keys are read by the source; checked here
        except camera.CameraSettingsError as e:
            raise MappingError(str(e)) from None
        kw = {key: t.pair(key, None) for key in ("x_range", "y_range", "active") if key in t}
        if "active" in kw and not (0.0 <= kw["active"][0] and kw["active"][1] <= 1.0):
            t.fail("active", f"expected [min, max] within [0, 1], got {d['active']!r}")
        if "home" in t:
            kw["home"] = t.vector("home", None, 3)
        if "z" in t:
            kw["z"] = t.number("z", 0.0)
        if "max_speed" in t:
            kw["max_speed"] = t.number("max_speed", 1.0, 0.0, lo_open=True)
        if "force_gain" in t:
            kw["force_gain"] = t.number("force_gain", 0.0, 0.0)
        return cls(**kw)

    def target(self, palm_center: np.ndarray) -> np.ndarray:
        """Scene position for a palm centre in normalised image coords (unmirrored)."""
        a0, a1 = self.active
        u = float(np.clip(((1.0 - palm_center[0]) - a0) / (a1 - a0), 0.0, 1.0))  # mirrored like a selfie
        v = float(np.clip((palm_center[1] - a0) / (a1 - a0), 0.0, 1.0))
        x = self.x_range[0] + u * (self.x_range[1] - self.x_range[0])
        y = self.y_range[1] - v * (self.y_range[1] - self.y_range[0])  # image y grows downwards
        return np.array([x, y, self.z])


@dataclass
class InteractionOutput:
    state: str
    events: list[GestureEvent] = field(default_factory=list)
    control: Control = field(default_factory=Control)
    hand: HandObservation | None = None


def _ratio(a: HandObservation, b: HandObservation) -> float:
    """How much the two hands' palm widths differ, as a factor >= 1."""
    k = a.palm_width / max(b.palm_width, 1e-6)
    return max(k, 1.0 / max(k, 1e-6))


class Interaction:
    """Follows one visitor's hand, classifies its gestures and drives the state machine.

    Follows the hand that engaged while it is visible; otherwise the largest (nearest) hand, an
    open one before a closed one. An open followed hand lost for a moment is waited for unless
    another hand scores 1.25x more: for up to max_gap_s while it was sweeping sideways, for up to
    hold_lost_s whatever it did (in dim light a hand drops out for a frame or two).
    Call update() once per frame with the frame's time and all observed hands.
    """

    def __init__(self, mapping: ControlMapping | None = None, config: GestureConfig = DEFAULT) -> None:
        self.mapping = mapping or ControlMapping()
        self.cfg = config
        self.classifier = GestureClassifier(config)
        self.reset()

    def reset(self) -> None:
        self.state = IDLE
        self.classifier.reset()
        self._followed: HandObservation | None = None
        self._last_seen: float | None = None
        self._sweep = 0.0  # the followed hand's sideways speed at its last sighting (palm widths / s)
        self._missed = False  # a frame without the followed hand since it was last fed
        self._released_at: float | None = None
        self._target: np.ndarray | None = None
        self._raw_prev: tuple[float, np.ndarray] | None = None
        self._last_t: float | None = None
        self._period = FramePeriod()  # every gap test allows half a frame for rounding

    def _pick(self, hands: list[HandObservation]) -> HandObservation | None:
        if not hands:
            return None
        prev = self._followed
        best = max(hands, key=self._score)
        if prev is not None:
            pc = prev.palm_center_px
            same = [h for h in hands if self._near(h) is h]
            if self.state == IDLE and self._moving(prev):
                # a fist of another size is not the continuation of an open hand sweeping
                # sideways: in dim light a waving hand drops out mid-swing and a signer's fist
                # within reach had been followed in its place, its positions fed to the wave
                # (dim6_06: 47 px open, 29 px fist); one of about its size is that hand closing
                same = [h for h in same if h.is_open or _ratio(h, prev) < self.cfg.fist_size_ratio]
            near = min(same, key=lambda h: float(np.linalg.norm(h.palm_center_px - pc))) if same else None
            if near is not None:
                if self.state == ENGAGED:
                    return near  # the engaged hand keeps control while visible
                if near.is_open and not best.is_open:
                    return near  # a fist cannot wave or push: it never takes over from an open hand
                return near if best is near or self._score(near) >= 0.8 * self._score(best) else best
            if self._waiting(prev) and self._score(best) < 1.25 * self._score(prev):
                return None  # the followed hand is out of sight for a moment: wait for it
        return best

    def _waiting(self, prev: HandObservation) -> bool:
        """An open followed hand lost for less than max_gap_s while sweeping sideways or growing
        is waited for rather than replaced by another one: a fast wave blurred in dim light drops out for a
        few frames, and a bystander's hand taking over would restart the wave's history. A hand
        lost while slow has more likely gone: the next one is taken after hold_lost_s (in dim
        light any hand drops out for a frame or two: a push that began as its hand was lost for
        two frames had been restarted by a signer's hand taken in the gap)."""
        if self._last_seen is None or self._last_t is None:
            return False
        gap, fdt = self._last_t - self._last_seen, self._period.dt
        if prev.is_open and not longer(gap, self.cfg.hold_lost_s, fdt):
            return True  # dropped for a frame or two, whatever it was doing
        return self._moving(prev) and not longer(gap, self.cfg.max_gap_s, fdt)

    def _moving(self, prev: HandObservation) -> bool:
        """Whether the followed hand is open and was, when last seen, sweeping sideways (fast, or
        over wave_min_swing palm widths in the last hold_swing_s: a fast wave is seen mostly at
        its turning points in dim light, where it is slow) or growing (a push smeared the same
        way: a signer's hand taken in the gap restarted the push's history, dim5_06)."""
        if not prev.is_open:
            return False
        c = self.classifier
        return (self._sweep >= self.cfg.hold_sweep_speed
                or c.sideways(self.cfg.hold_swing_s) >= self.cfg.wave_min_swing
                or c.push.size_rate() >= self.cfg.hold_grow_rate)

    @staticmethod
    def _score(h: HandObservation) -> float:
        """Which hand to follow while idle: the nearest (largest), an open one before a fist (only an
        open hand can wave or push; a passer-by's closed hand must not hide the visitor's)."""
        return h.palm_width * (1.0 if h.is_open else 0.6)

    def update(self, t: float, hands: list[HandObservation] | None,
               frame: int | None = None) -> InteractionOutput:
        cfg = self.cfg
        dt = 0.0 if self._last_t is None else max(t - self._last_t, 0.0)
        self._last_t = t
        self._period.update(t)
        hand = self._pick(hands or [])
        events: list[GestureEvent] = []
        if hand is not None:
            if self._followed is not None and hand is not self._near(hand):
                # a different hand: its history starts now (a waving episode under way goes on)
                old = self.classifier
                self.classifier = GestureClassifier(self.cfg)
                self.classifier.carry_episode(old)
                self._sweep = 0.0
            elif self._followed is not None and t > self._last_seen:
                dx = abs(float(hand.palm_center_px[0] - self._followed.palm_center_px[0]))
                self._sweep = dx / (max(hand.palm_width, 1e-6) * (t - self._last_seen))
            self._followed = hand
            self._last_seen = t
            for g in self.classifier.update(t, hand, missed=self._missed, frame_dt=self._period.dt):
                events.append(GestureEvent(t=t, gesture=g, frame=frame))
            self._missed = False
        else:
            self._missed = True
            if self._last_seen is not None and longer(t - self._last_seen, cfg.max_gap_s, self._period.dt):
                self._followed = None
        for ev in events:
            if ev.gesture == "wave" and self.state == IDLE:
                self.state = ENGAGED
                self._target = None
                self._raw_prev = None
            elif ev.gesture == "push" and self.state == ENGAGED:
                self._release(t)
        if self.state == ENGAGED and (self._last_seen is None or t - self._last_seen > cfg.lost_timeout_s):
            self._release(t)
        if self.state == RELEASED and t - self._released_at >= cfg.released_hold_s:
            self.state = IDLE
        control = self._control(t, dt, hand)
        return InteractionOutput(state=self.state, events=events, control=control, hand=hand)

    def _near(self, hand: HandObservation) -> HandObservation | None:
        """`hand` if it continues the followed one (close to it and of about its size), else None.
        The size test keeps a bystander's hand that passes close by, nearer the camera, from
        being taken for the followed hand (its larger palm would look like a push)."""
        prev = self._followed
        if prev is None:
            return None
        d = np.linalg.norm(hand.palm_center_px - prev.palm_center_px)
        k = hand.palm_width / max(prev.palm_width, 1e-6)
        if max(k, 1.0 / max(k, 1e-6)) > self.cfg.same_hand_size_ratio:
            return None
        return hand if d <= self._reach() * prev.palm_width else None

    def _reach(self) -> float:
        """How far (palm widths) the followed hand may have gone since it was last seen."""
        gap = 0.0 if self._last_seen is None or self._last_t is None else self._last_t - self._last_seen
        return self.cfg.same_hand_dist + self.cfg.bridge_speed * max(gap - 0.05, 0.0)

    def _release(self, t: float) -> None:
        self.state = RELEASED
        self._released_at = t
        self._target = None
        self._raw_prev = None

    def _control(self, t: float, dt: float, hand: HandObservation | None) -> Control:
        m = self.mapping
        if self.state != ENGAGED:
            return Control()
        if hand is None:
            tgt = None if self._target is None else tuple(float(v) for v in self._target)
            return Control(target=tgt)
        s = self.classifier.last
        centre = np.array([s.x / hand.image_size[0], s.y / hand.image_size[1]]) if s else hand.palm_center
        raw = m.target(centre)
        force = np.zeros(3)
        if self._raw_prev is not None and t > self._raw_prev[0]:
            force = m.force_gain * (raw - self._raw_prev[1]) / (t - self._raw_prev[0])
        self._raw_prev = (t, raw)
        if self._target is None:
            self._target = m.start  # never jump: move from the rest position at max_speed
        if dt <= 0:
            new, vel = self._target, np.zeros(3)
        else:
            step = raw - self._target
            n = float(np.linalg.norm(step))
            lim = m.max_speed * dt
            new = self._target + (step * (lim / n) if n > lim else step)
            vel = (new - self._target) / dt
        self._target = new
        return Control(
            target=tuple(float(v) for v in new),
            velocity=tuple(float(v) for v in vel),
            force=tuple(float(v) for v in force),
        )
