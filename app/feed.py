"""Frames for the main loop: the visitor's source, camera loss and retry, attract mode.

`Feed.next()` returns one `FeedFrame` per loop iteration, or None when a file source ends.

- With `threaded`, tracking of the next frame runs in a worker thread while the loop simulates
  and renders the current one. The loop always waits for frame k before using it, so a file
  source gives the same frames and hands in the same order every time (deterministic).
- A camera is read in a thread of its own that keeps only the newest frame: frames that came in
  while the loop was busy are stale and dropped, and a camera that stalls never blocks the loop.
- A live camera that fails (an exception, or its iterator ending) is not the end: the feed keeps
  producing empty frames at the nominal rate with a notice, tries to reopen the camera every
  `retry` seconds and carries on when it is back.
- Attract mode (live only): after `attract_after` seconds with no hand, the hands of a bundled
  landmark recording drive the scene (looped) until the camera sees a hand again.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from app.pacing import DueClock, Ticker
from gestures.types import Frame

log = logging.getLogger("waterdrop.feed")


@dataclass
class FeedFrame:
    t: float  # source timestamp (s)
    index: int
    image: object | None  # BGR frame or None
    hands: list  # HandObservation list (possibly empty)
    notice: str | None = None  # e.g. camera lost
    attract: bool = False  # hands come from the attract recording
    restart: bool = False  # the interaction should start afresh (visitor arrived, demo restarted)
    track_ms: float = 0.0
    skipped: list = field(default_factory=list)  # (t, hands) of camera frames dropped before this one


def usable_image(img) -> np.ndarray | None:
    """The frame as the 8-bit BGR picture the tracker takes, or None for a frame to skip.

    Cameras deliver odd frames now and then: grey (one channel) and BGRA ones are converted;
    None, empty, non-8-bit and other shapes are skipped."""
    if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.ndim not in (2, 3):
        return None
    if img.size == 0:
        return None
    if img.ndim == 2 or img.shape[2] == 1:
        import cv2

        return cv2.cvtColor(img.reshape(img.shape[:2]), cv2.COLOR_GRAY2BGR)
    if img.shape[2] == 4:
        import cv2

        return cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    return img if img.shape[2] == 3 else None


def track(tracker, frame: Frame) -> tuple[Frame, float]:
    """The frame with its hands tracked (an unusable picture: no hands), and the tracking ms.
    A tracker that fails on one picture skips that frame's hands: a kiosk keeps going."""
    img = usable_image(frame.image)
    hands: list = []
    t0 = time.perf_counter()
    if img is not None:
        try:
            hands = list(tracker.observe(Frame(index=frame.index, t=frame.t, image=img)))
        except Exception as e:  # noqa: BLE001 - one bad picture must not stop the loop
            log.warning("tracking failed on frame %d (%s: %s); frame skipped", frame.index,
                        type(e).__name__, e)
    ms = (time.perf_counter() - t0) * 1000.0
    return Frame(index=frame.index, t=frame.t, image=img, hands=hands), ms


class _Opened:
    """An open source and its iterator."""

    def __init__(self, src) -> None:
        self.src = src
        self.it: Iterator = iter(src)

    def next(self, timeout: float | None = None):
        """The next frame; None only for a camera read in a thread that gave nothing in time."""
        return next(self.it)

    def close(self) -> None:
        try:
            self.src.close()
        except Exception:  # noqa: BLE001 - closing a broken camera must not stop the kiosk
            log.debug("closing source failed", exc_info=True)


class _CameraReader(_Opened):
    """A live source read in its own thread, keeping only the newest frame, so a camera that
    stalls (a driver reconnecting, a device unplugged that has not errored yet) never blocks
    the loop: `next(timeout)` returns None when no new frame came in time.

    With a tracker, every camera frame is tracked here, as it arrives, and the hands of the
    frames the loop skips are kept (`skipped`): the gesture classifiers then see the camera's
    full rate even when the loop runs slower than the camera."""

    def __init__(self, src, tracker=None, keep: int = 120) -> None:
        super().__init__(src)
        self._tracker = tracker
        self._cond = threading.Condition()
        self._latest = None
        self._latest_ms = 0.0
        self._seq = self._seen = 0
        self._history: deque = deque(maxlen=keep)  # (seq, t, hands) of tracked frames
        self.skipped: list[tuple[float, list]] = []
        self.track_ms = 0.0
        self._error: BaseException | None = None
        self._done = self._stop = False
        self._thread = threading.Thread(target=self._read, name="camera", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            for frame in self.it:
                ms = 0.0
                if self._tracker is not None and frame.hands is None:
                    frame, ms = track(self._tracker, frame)
                with self._cond:
                    self._seq += 1
                    self._latest, self._latest_ms = frame, ms
                    if frame.hands is not None:
                        self._history.append((self._seq, float(frame.t), frame.hands))
                    self._cond.notify_all()
                if self._stop:
                    return
        except BaseException as e:  # noqa: BLE001 - handed to the loop's thread
            self._error = e
        finally:
            with self._cond:
                self._done = True
                self._cond.notify_all()

    def next(self, timeout: float | None = None):
        deadline = time.monotonic() + (timeout if timeout is not None else 1e9)
        with self._cond:
            while self._seq == self._seen and not self._done:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            if self._seq != self._seen:
                # Frames overwritten meanwhile were stale: dropped, but their hands are kept.
                self.skipped = [(t, h) for q, t, h in self._history if self._seen < q < self._seq]
                self._seen = self._seq
                self.track_ms = self._latest_ms
                return self._latest
            if self._error is not None:
                raise self._error
            raise StopIteration

    def close(self) -> None:
        self._stop = True
        super().close()
        self._thread.join(timeout=2.0)


class _Attract:
    """Plays the hands of a landmark recording on the loop's clock, looped."""

    def __init__(self, open_attract: Callable[[], object], now: float) -> None:
        self._open = open_attract
        self._it = _Opened(open_attract())
        self._t0 = now
        self._hands: list = []

    def hands(self, now: float) -> tuple[list, bool]:
        """The hands due at `now`, and whether the recording started over (a fresh demo)."""
        elapsed = now - self._t0
        while True:
            try:
                rec = self._it.next()
            except StopIteration:
                self._it.close()
                self._it = _Opened(self._open())
                self._t0 = now
                return self._hands, True
            self._hands = list(rec.hands or [])
            if rec.t >= elapsed:  # take every recorded frame that is due
                return self._hands, False

    def close(self) -> None:
        self._it.close()


class Feed:
    """The loop's frames; see the module docstring.

    wait_for_camera: the first open may fail (a kiosk that boots before its camera): the feed
    then starts as a camera that is not there yet, looks for it every `poll` seconds and plays
    attract mode meanwhile. Without it, the first open must work (a failure is bad input)."""

    def __init__(
        self,
        open_source: Callable[[], object],
        *,
        tracker=None,
        live: bool | None = None,
        fps: float | None = None,
        retry: float = 1.0,
        poll: float = 3.0,
        wait_for_camera: bool = False,
        open_attract: Callable[[], object] | None = None,
        attract_after: float = 20.0,
        threaded: bool = True,
        camera_thread: bool = True,
        track_every_frame: bool = True,
        stall_after: float = 5.0,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self._open_source = open_source
        self._tracker = tracker
        self._clock = clock
        self._retry, self._poll = retry, poll
        self._open_attract = open_attract
        self._attract_after = attract_after
        src = self._first_open(wait_for_camera)
        self.live = True if src is None else (bool(getattr(src, "is_live", False)) if live is None else live)
        # A camera gets its own reader thread (never blocks the loop); files are read in order.
        self._camera_thread = camera_thread and self.live
        self._track_in_camera = track_every_frame and self._camera_thread and tracker is not None
        self._stall_after = stall_after
        self.fps = float(fps or getattr(src, "fps", 0) or 30.0)
        self._ticker = Ticker(self.fps, clock, sleep)
        self.lost_since: float | None = None
        self.reconnects = 0
        self._next_retry = 0.0
        self._notice = ""
        self._synthetic = 0
        self._last_hand = clock()
        self._attract: _Attract | None = None
        self._ended = False
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="track") if threaded else None
        self._last_frame_at = clock()
        self._pending: Future | None = None
        self._main: _Opened | None = None
        if src is not None:
            self._main = self._wrap(src)
        else:
            self._missing("camera not found - retrying", self._poll)

    def _first_open(self, wait: bool):
        if not wait:
            return self._open_source()
        try:
            return self._open_source()
        except Exception as e:  # noqa: BLE001 - no camera yet: the kiosk waits for one
            log.warning("no camera (%s); attract mode until one appears, looking every %.0f s",
                        e, self._poll)
            return None

    # --- the public side ---------------------------------------------------------------------

    def next(self) -> FeedFrame | None:
        if self._pool is None:
            return self._produce()
        if self._pending is None:
            self._pending = self._pool.submit(self._produce)
        ff = self._pending.result()
        self._pending = self._pool.submit(self._produce) if ff is not None else None
        return ff

    def close(self) -> None:
        if self._pending is not None:
            try:
                self._pending.result()
            except Exception:  # noqa: BLE001
                pass
            self._pending = None
        if self._pool is not None:
            self._pool.shutdown(wait=True)
        for o in (self._main, self._attract):
            if o is not None:
                o.close()
        self._main = self._attract = None

    # --- one frame (runs in the worker thread) -----------------------------------------------

    def _wrap(self, src) -> _Opened:
        if self._camera_thread:
            return _CameraReader(src, tracker=self._tracker if self._track_in_camera else None)
        return _Opened(src)

    def _produce(self) -> FeedFrame | None:
        if self._ended:
            return None
        ff = self._read_main()
        if ff is None:
            self._ended = True
            return None
        if self.live:
            self._attract_step(ff)
        return ff

    def _read_main(self) -> FeedFrame | None:
        if self._main is None:
            return self._missing_frame()
        try:
            frame = self._main.next(timeout=max(2.5 / self.fps, 0.1))
        except StopIteration:
            if not self.live:
                return None
            self._lose("camera stream ended")
            return self._missing_frame()
        except Exception as e:  # noqa: BLE001 - a live camera failing must not stop the kiosk
            if not self.live:
                raise
            self._lose(f"{type(e).__name__}: {e}")
            return self._missing_frame()
        if frame is None:  # the camera is late: keep the scene going meanwhile
            return self._stalled_frame()
        self._last_frame_at = self._clock()
        ff = self._observe(frame)
        if isinstance(self._main, _CameraReader):
            ff.skipped = self._main.skipped
            ff.track_ms = ff.track_ms or self._main.track_ms
        return ff

    def _stalled_frame(self) -> FeedFrame:
        now = self._clock()
        if now - self._last_frame_at > self._stall_after:
            self._lose(f"no frame for {now - self._last_frame_at:.1f} s")
            return self._missing_frame()
        return self._empty_frame(now, "camera not responding")

    def _empty_frame(self, now: float, notice: str) -> FeedFrame:
        self._synthetic += 1
        return FeedFrame(t=now, index=-self._synthetic, image=None, hands=[], notice=notice)

    def _observe(self, frame) -> FeedFrame:
        ms = 0.0
        if frame.hands is None and self._tracker is not None:
            frame, ms = track(self._tracker, frame)
        return FeedFrame(t=float(frame.t), index=int(frame.index), image=frame.image,
                         hands=list(frame.hands or []), track_ms=ms)

    def _lose(self, why: str) -> None:
        log.warning("camera lost (%s); retrying every %.1f s", why, self._retry)
        if self._main is not None:
            self._main.close()
        self._main = None
        self._missing("camera lost - reconnecting", self._retry)

    def _missing(self, notice: str, every: float) -> None:
        now = self._clock()
        self.lost_since = now
        self._notice, self._retry_every = notice, every
        self._next_retry = now + every
        self._ticker.restart()

    def _missing_frame(self) -> FeedFrame:
        # Empty frames at the nominal rate while no camera delivers; nothing else blocks.
        now = self._ticker.wait()
        if now >= self._next_retry:
            self._next_retry = now + self._retry_every
            try:
                self._main = self._wrap(self._open_source())
            except Exception as e:  # noqa: BLE001
                log.debug("camera retry failed: %s", e)
            else:
                self._last_frame_at = now
                self.reconnects += 1
                log.info("camera found after %.1f s", now - (self.lost_since or now))
                self.lost_since = None
                return self._read_main()
        return self._empty_frame(now, self._notice)

    def _attract_step(self, ff: FeedFrame) -> None:
        now = self._clock()
        if ff.hands:
            self._last_hand = now
            if self._attract is not None:
                log.info("visitor arrived; attract mode off")
                self._attract.close()
                self._attract = None
                ff.restart = True
            return
        started = self._attract is None
        if started and not self._start_attract(now):
            return
        try:
            ff.hands, looped = self._attract.hands(now)
            ff.restart = started or looped
        except Exception as e:  # noqa: BLE001 - a demo file broken half way must not stop the kiosk
            log.error("attract recording unusable (%s); attract mode off", e)
            self._attract.close()
            self._attract, self._open_attract = None, None
            return
        ff.attract = True

    def _start_attract(self, now: float) -> bool:
        """Attract mode starts after a quiet spell, or at once while there is no camera."""
        quiet = now - self._last_hand >= self._attract_after
        if self._open_attract is None or not (quiet or self._main is None):
            return False
        try:
            self._attract = _Attract(self._open_attract, now)
        except Exception as e:  # noqa: BLE001 - a broken demo file must not stop the kiosk
            log.error("attract recording unusable (%s); attract mode off", e)
            self._open_attract = None
            return False
        log.info("%s; attract mode on", "no camera" if self._main is None
                 else f"no visitor for {self._attract_after:.0f} s")
        return True


class RealtimeSource:
    """A file source played like a camera: frame k is due k / fps seconds after the start on the
    wall clock; the consumer waits for it, and when it is late it gets the newest due frame (the
    older ones are read and dropped, as a camera that keeps only its newest frame would).

    Frames are read from disk as they are needed, one ahead at most, so a file of any length
    plays in bounded memory; decoding the dropped frames costs the consumer's time, as a camera
    driver's work would. For measuring the live loop on recorded input; not deterministic."""

    is_live = False

    def __init__(self, src, *, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self._src = src
        self.fps = float(getattr(src, "fps", 30.0) or 30.0)
        self.size = getattr(src, "size", None)
        self._clock, self._sleep = clock, sleep
        self.skipped = 0

    def __iter__(self):
        it = iter(self._src)
        pending = next(it, None)
        due = DueClock(self._clock, self._sleep)
        if pending is not None:
            due.due(pending.t)  # the first frame is due now
        while pending is not None:
            frame, pending = pending, None
            for nxt in it:  # catch up: while the following frame is due already, drop this one
                if due.overdue(nxt.t):
                    frame = nxt
                    self.skipped += 1
                else:
                    pending = nxt
                    break
            due.wait(frame.t)
            yield frame

    def close(self) -> None:
        self._src.close()


class LoopingSource:
    """A file source played over and over (the soak test): each pass starts one frame after the
    last one ended, so times and indices keep increasing and the loop sees one long visit."""

    is_live = False

    def __init__(self, open_file: Callable[[], object]) -> None:
        self._open = open_file
        self._src = open_file()
        self.fps = float(getattr(self._src, "fps", 30.0) or 30.0)
        self.size = getattr(self._src, "size", None)
        self.passes = 0

    def __iter__(self):
        offset, index = 0.0, 0
        while True:
            last = None
            for f in self._src:
                last = f.t
                yield Frame(index=index, t=offset + f.t, image=f.image, hands=f.hands)
                index += 1
            if last is None:
                return  # an empty pass would loop for ever
            offset += last + 1.0 / self.fps
            self._src.close()
            self._src = self._open()
            self.passes += 1

    def close(self) -> None:
        self._src.close()
