"""The paced main loop: feed -> interaction -> sim.advance -> render -> HUD -> sink.

One `Kiosk.step()` is one source frame. The frame interval comes from the source's timestamps
(app.pacing), so a replayed file gives the same simulation every time; live, the simulation runs
in slow motion by the measured factor when the machine cannot keep up, and stale camera frames
are dropped (counted, shown). A SimError resets the scene and the loop goes on.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.pacing import DueClock, Pacer

log = logging.getLogger("waterdrop.loop")

SETTLE_S = 0.5  # simulated seconds after a (re)start before density errors count


@dataclass
class FrameRecord:
    index: int  # source frame index (negative: a frame made while the camera was lost)
    t: float  # source time (s)
    sim_time: float  # simulated time after this frame (s)
    state: str  # interaction state
    events: list[str]
    container: tuple[float, float, float] | None
    factor: float
    attract: bool
    ms: dict


@dataclass
class Summary:
    frames: int = 0
    wall_s: float = 0.0
    sim_time: float = 0.0
    dropped: int = 0
    resets: int = 0
    reconnects: int = 0
    first_frame_s: float | None = None  # wall seconds from loop start to the first frame out
    first_frame_age_s: float | None = None  # seconds from process start to the first frame out
    steady_wall_s: float = 0.0  # wall seconds from the first frame out to the last
    density_error_peak: float = 0.0  # largest max (rho - rho0) / rho0 at a frame's end, after SETTLE_S
    # Running sums over the frames after the first (a kiosk runs for days: no per-frame lists).
    factor_sum: float = 0.0
    substeps_sum: int = 0
    steady_frames: int = 0
    factor_last: float | None = None
    attract_frames: int = 0  # frames driven by the attract recording
    cameraless_frames: int = 0  # frames made while no camera delivered (lost, stalled, not found)
    records: list[FrameRecord] = field(default_factory=list)

    @property
    def fps(self) -> float:
        return self.frames / self.wall_s if self.wall_s > 0 else 0.0

    @property
    def steady_fps(self) -> float:
        """Frames per second after the first frame (which carries the kernels' compile time)."""
        return (self.frames - 1) / self.steady_wall_s if self.frames > 1 and self.steady_wall_s > 0 else 0.0

    def as_dict(self) -> dict:
        ms_keys = sorted({k for r in self.records for k in r.ms})
        steady = self.records[1:] or self.records
        mean_ms = {k: round(float(np.mean([r.ms.get(k, 0.0) for r in steady])), 3) for k in ms_keys}
        n = self.steady_frames
        return {
            "frames": self.frames, "wall_s": round(self.wall_s, 3), "fps": round(self.fps, 2),
            "fps_steady": round(self.steady_fps, 2),
            "sim_time": round(self.sim_time, 4), "dropped": self.dropped, "resets": self.resets,
            "reconnects": self.reconnects, "attract_frames": self.attract_frames,
            "cameraless_frames": self.cameraless_frames,
            "density_error_peak": round(self.density_error_peak, 5),
            "substeps_mean": round(self.substeps_sum / n, 2) if n else None,
            "slow_motion_mean": round(self.factor_sum / n, 3) if n else self.factor_last,
            "slow_motion_last": self.factor_last,
            "ms_mean": mean_ms,  # per frame, after the first
        }


class ContainerDrive:
    """Moves the container towards the hand's target with bounded speed and acceleration, in
    simulated time.

    The hand may start and stop abruptly (and a slow-motion factor shrinks the simulated frame),
    but an impulsive wall velocity change dv compresses water by about dv / c (water hammer):
    0.6 m/s against a 5 m/s sound speed is 12 %. Ramping the velocity at max_accel keeps the
    compression near a L / c^2 instead. The container brakes so that it stops on the target,
    and brakes to rest when the target goes away (the visitor let go)."""

    def __init__(self, max_speed: float, max_accel: float) -> None:
        self.max_speed, self.max_accel = float(max_speed), float(max_accel)
        self.reset()

    def reset(self) -> None:
        self.pos: np.ndarray | None = None
        self.vel = np.zeros(3)

    def step(self, target, current, dt: float) -> tuple[float, float, float] | None:
        """The container position at the end of a frame of dt simulated seconds."""
        if self.pos is None:
            if target is None:
                return None
            self.pos = np.asarray(current, dtype=np.float64).copy()
        if dt <= 0.0:
            return tuple(float(v) for v in self.pos)
        if target is None:
            want = np.zeros(3)
        else:
            d = np.asarray(target, dtype=np.float64) - self.pos
            dist = float(np.linalg.norm(d))
            # The fastest speed from which braking by max_accel * dt per frame still stops
            # within dist: k frames of braking cover a dt^2 k (k + 1) / 2.
            adt = self.max_accel * dt
            k = (math.sqrt(1.0 + 8.0 * dist / (adt * dt)) - 1.0) / 2.0
            speed = min(self.max_speed, adt * k, dist / dt)
            want = d / dist * speed if dist > 1e-12 else np.zeros(3)
        dv = want - self.vel
        n = float(np.linalg.norm(dv))
        lim = self.max_accel * dt
        if n > lim:
            dv *= lim / n
        self.vel = self.vel + dv
        self.pos = self.pos + self.vel * dt
        return tuple(float(v) for v in self.pos)


def _gestures(out) -> list[str]:
    return [getattr(e, "gesture", str(e)) for e in (getattr(out, "events", None) or [])]


def process_age() -> float | None:
    """Seconds since this process started (Linux /proc), for start-up time reports."""
    import os

    try:
        with open("/proc/self/stat") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return round(uptime - start_ticks / os.sysconf("SC_CLK_TCK"), 3)


def to_sim_control(ctrl, *, use_force: bool, move_container: bool = True, bounds=None):
    """gestures.Control -> sim.Control (target -> container position, force -> force).

    A scene driven by force (physics.external_force) keeps its container still."""
    import sim

    if ctrl is None:
        return sim.Control()
    target = getattr(ctrl, "target", None) if move_container else None
    if target is not None and bounds is not None:
        lo, hi = bounds
        target = tuple(float(min(max(v, a), b)) for v, a, b in zip(target, lo, hi, strict=True))
    force = tuple(float(v) for v in getattr(ctrl, "force", (0.0, 0.0, 0.0))) if use_force else (0.0, 0.0, 0.0)
    return sim.Control(container_position=target, force=force)


def container_bounds(cfg) -> tuple[tuple, tuple] | None:
    """Where the container's reference point may go so its walls stay inside the world."""
    c = cfg.container
    if c.kind == "none":
        return None
    if c.kind == "glass":
        half = (c.radius, 0.0, c.radius)
    else:
        half = tuple(s / 2 for s in c.size)
    margin = cfg.h
    lo = tuple(w + hh + margin for w, hh in zip(cfg.world_min, half, strict=True))
    hi = tuple(w - hh - margin for w, hh in zip(cfg.world_max, half, strict=True))
    lo = tuple(min(a, p) for a, p in zip(lo, c.position, strict=True))
    hi = tuple(max(b, p) for b, p in zip(hi, c.position, strict=True))
    if c.kind == "glass":  # the glass stands on its floor: only slide it
        lo = (lo[0], c.position[1], lo[2])
        hi = (hi[0], c.position[1], hi[2])
    return lo, hi


class Kiosk:
    """Owns one run of the loop. `make_interaction()` builds a fresh gestures.Interaction."""

    def __init__(
        self,
        *,
        fluid,
        feed,
        make_interaction: Callable[[], object],
        pacer: Pacer,
        renderer=None,
        sink=None,
        hud=None,
        hint: str | None = None,
        pace_wall: bool = False,
        present_size: tuple[int, int] | None = None,
        log_every: float = 5.0,
        keep_records: bool = True,
        on_frame: Callable[[int], None] | None = None,
        accepted_density_error: float | None = None,
        drive: ContainerDrive | None = None,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.fluid = fluid
        self.feed = feed
        self._make_interaction = make_interaction
        self.interaction = make_interaction()
        self.pacer = pacer
        self.renderer = renderer
        self.sink = sink
        self.hud = hud  # callable(img, lines, skeleton, hint) -> img, or None
        self.show_hud = hud is not None
        self.hint = hint
        self.pace_wall = pace_wall  # file source shown in a window: play at the file's rate
        self.present_size = present_size  # scale to the window before the HUD: sharp text
        self.log_every = log_every
        self.keep_records = keep_records
        self.on_frame = on_frame
        self.accepted_density_error = accepted_density_error
        self.drive = drive
        self._here = None  # the container's position after the last frame
        self._warned_density = False
        self._clock, self._sleep = clock, sleep
        cfg = fluid.cfg
        self._use_force = bool(getattr(cfg, "external_force", False))
        self._bounds = container_bounds(cfg)
        self._move_container = cfg.container.kind != "none" and not self._use_force
        self.summary = Summary()
        self.last_gesture: str | None = None
        self._state = "idle"
        self._t_loop = 0.0
        self._start: float | None = None
        self._due = DueClock(clock, sleep)
        self._last_log = 0.0
        self._fps_ema: float | None = None
        self._last_frame_end: float | None = None

    def reset_scene(self) -> None:
        self.fluid.reset()
        self.interaction = self._make_interaction()
        if self.drive is not None:
            self.drive.reset()
        self._here = None

    def step(self) -> bool:
        """One frame. False when the source ended or the window asked to quit."""
        clock = self._clock
        t0 = clock()
        if self._start is None:
            self._start = t0
        ff = self.feed.next()
        t_fed = clock()
        if ff is None:
            return False
        interval = self.pacer.interval(ff.t)
        self._t_loop += interval
        out, events = self._interact(ff)
        sim_dt = self.pacer.sim_interval(interval)
        control = self._control(out, sim_dt)
        ts = clock()
        state = self._simulate(sim_dt, control, ff.t)
        sim_wall = clock() - ts
        tr = clock()
        img = self._picture(state, ff, out)
        render_wall = clock() - tr
        tw = clock()
        if self.pace_wall:
            self._due.wait(ff.t)
        waited = clock() - tw
        quit_asked = self._present(img)
        t_end = clock()
        # time blocked on the feed or waiting for the frame's due time is not the loop's cost
        self.pacer.observe(sim_wall, sim_dt, (t_end - t_fed) - waited)
        self._account(ff, state, events, {
            "feed_wait": (t_fed - t0) * 1e3, "track": ff.track_ms, "sim": sim_wall * 1e3,
            "render": render_wall * 1e3, "frame": (t_end - t0) * 1e3}, t_end)
        return not quit_asked

    # --- the steps of one frame ---------------------------------------------------------------

    def _interact(self, ff) -> tuple[object, list[str]]:
        """The frame's hands through the state machine; returns its output and the gesture names."""
        if ff.restart:
            self.interaction = self._make_interaction()
        events: list[str] = []
        if not ff.attract:
            # Camera frames the loop was too slow to show were still tracked: the classifiers
            # get them in order, at their own times, so gestures keep the camera's full rate.
            for t_h, hands_h in ff.skipped:
                lag = ff.t - t_h
                if 0.0 < lag < self.pacer.max_gap:
                    events += _gestures(self.interaction.update(self._t_loop - lag, hands_h))
        out = self.interaction.update(self._t_loop, ff.hands)
        self._state = getattr(out, "state", "idle")
        events += _gestures(out)
        if events:
            self.last_gesture = events[-1]
            log.info("t=%.2f frame %d: %s -> %s", ff.t, ff.index, ", ".join(events), self._state)
        return out, events

    def _control(self, out, sim_dt: float):
        """The sim.Control of this frame; the container drive ramps the target's motion."""
        control = to_sim_control(getattr(out, "control", None), use_force=self._use_force,
                                 move_container=self._move_container, bounds=self._bounds)
        if self.drive is not None and self._move_container:
            if self._here is None:
                self._here = (self.fluid.state().container or {}).get("position", (0.0, 0.0, 0.0))
            control.container_position = self.drive.step(control.container_position, self._here, sim_dt)
        return control

    def _simulate(self, sim_dt: float, control, t: float):
        """Advance the fluid; a SimError resets the scene and the loop goes on."""
        import sim

        try:
            self.fluid.advance(sim_dt, control)
        except sim.SimError as e:
            self.summary.resets += 1
            log.error("simulation failed at t=%.2f (%s); scene reset", t, e)
            self.reset_scene()
        state = self.fluid.state()
        self._here = (state.container or {}).get("position")
        return state

    def _picture(self, state, ff, out):
        if self.renderer is None:
            return None
        img = self.renderer.frame(state.positions, state.container)
        if self.present_size is not None:
            from app.sinks import fit

            img = fit(img, self.present_size)
        if self.show_hud and self.hud is not None:
            # the inset shows the camera's picture and the state, away from the water
            img = self.hud(img, self._hud_lines(ff), self._skeleton(out), self.hint, camera=ff.image,
                           state=self._state, keep_clear=getattr(self.renderer, "keep_clear", None))
        return img

    def _present(self, img) -> bool:
        """Hand the picture to the sink and act on its keys; True when it asked to quit."""
        quit_asked = False
        if self.sink is None or img is None:
            return quit_asked
        for cmd in self.sink.write(img) or ():
            if cmd == "quit":
                quit_asked = True
            elif cmd == "reset":
                log.info("scene reset (key)")
                self.reset_scene()
            elif cmd == "hud":
                self.show_hud = not self.show_hud
        return quit_asked

    def run(self, frames: int | None = None, until: Callable[[], bool] | None = None) -> Summary:
        """Steps until the source ends, `frames` frames are out, or `until()` says stop."""
        try:
            while (frames is None or self.summary.frames < frames) and not (until and until()):
                if not self.step():
                    break
        except KeyboardInterrupt:
            # Stopping the kiosk by hand is a normal end: keep what was written.
            self._finish()
            raise
        except BaseException:
            self.feed.close()  # the caller decides what happens to a half-written output
            raise
        self._finish()
        s = self.summary
        s.dropped = self.pacer.dropped
        s.reconnects = getattr(self.feed, "reconnects", 0)
        s.wall_s = (self._clock() - self._start) if self._start is not None else 0.0
        return s

    # --- helpers ------------------------------------------------------------------------------

    def _finish(self) -> None:
        self.feed.close()
        if self.sink is not None:
            self.sink.close()

    def _account(self, ff, state, events, ms, t_end) -> None:
        s = self.summary
        s.frames += 1
        s.sim_time = float(state.time)
        s.factor_last = self.pacer.factor
        s.attract_frames += bool(ff.attract)
        s.cameraless_frames += ff.index < 0
        if s.first_frame_s is None:
            s.first_frame_s = t_end - self._start
            s.first_frame_age_s = process_age()
            self._first_end = t_end
        s.steady_wall_s = t_end - self._first_end
        st = self.fluid.stats()
        err = float(st.get("density_error_max", 0.0))
        if s.frames > 1:
            s.steady_frames += 1
            s.factor_sum += self.pacer.factor
            s.substeps_sum += int(st.get("substeps", 0))
        # The seeded lattice needs a moment to settle; the scene's figure is for water in motion.
        if float(state.time) >= SETTLE_S and err > s.density_error_peak:
            s.density_error_peak = err
            lim = self.accepted_density_error
            if lim is not None and err > lim and not self._warned_density:
                self._warned_density = True
                log.warning("density error %.3f above the %.3f the scene accepts (frame %d)", err, lim,
                            s.frames)
        if self._last_frame_end is not None:
            dt = t_end - self._last_frame_end
            if dt > 0:
                self._fps_ema = 1.0 / dt if self._fps_ema is None else 0.9 * self._fps_ema + 0.1 / dt
        self._last_frame_end = t_end
        c = state.container or {}
        pos = tuple(float(v) for v in c["position"]) if "position" in c else None
        if self.keep_records:
            s.records.append(FrameRecord(ff.index, ff.t, float(state.time), self._state, events, pos,
                                         self.pacer.factor, ff.attract, ms))
        if self.on_frame is not None:
            self.on_frame(s.frames)
        if t_end - self._last_log >= self.log_every:
            self._last_log = t_end
            log.info("frame %d: %.1f fps, slow-motion x%.2f, dropped %d, %s substeps, density error "
                     "max %.3f, state %s%s", s.frames, self._fps_ema or 0.0, self.pacer.factor,
                     self.pacer.dropped, st.get("substeps"), st.get("density_error_max", float("nan")),
                     self._state, " (attract)" if ff.attract else "")

    def _hud_lines(self, ff) -> list[str]:
        lines = [f"{self._fps_ema or 0.0:4.1f} fps   slow motion x{self.pacer.factor:.2f}",
                 f"{self._state.upper()}   last gesture: {self.last_gesture or '-'}"]
        if self.pacer.dropped:
            lines.append(f"dropped frames: {self.pacer.dropped}")
        if ff.attract:
            lines.append("demo - wave to take over")
        if ff.notice:
            lines.append(ff.notice)
        if self.summary.resets:
            lines.append(f"scene resets: {self.summary.resets}")
        return lines

    @staticmethod
    def _skeleton(out):
        hand = getattr(out, "hand", None)
        if hand is None:
            return None
        pts = np.array(hand.landmarks, dtype=np.float64)[:, :2]
        pts[:, 0] = 1.0 - pts[:, 0]  # the scene follows the hand mirrored (selfie view): so does the skeleton
        return [pts]
