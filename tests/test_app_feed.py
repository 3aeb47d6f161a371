"""The loop's feed: a live camera that fails is retried every second and resumes; attract mode
starts after a quiet spell and stops when a visitor shows a hand. No Taichi, no MediaPipe: the
camera is a stand-in that fails on cue, the clock a counter."""

from __future__ import annotations

import numpy as np
import pytest
from app_fakes import Clock

from app.feed import Feed, RealtimeSource
from gestures.types import Frame, HandObservation


class Camera:
    """Frames at 30 fps on the shared clock; raises OSError after `fail_after` frames."""

    is_live = True
    fps = 30.0
    size = (64, 48)

    def __init__(self, clock: Clock, fail_after: int | None = None, hands=None) -> None:
        self.clock, self.fail_after, self.hands = clock, fail_after, hands
        self.closed = False

    def __iter__(self):
        i = 0
        while True:
            if self.fail_after is not None and i >= self.fail_after:
                raise OSError("camera unplugged")
            self.clock.sleep(1 / 30)
            yield Frame(index=i, t=self.clock(), image=np.zeros((48, 64, 3), np.uint8),
                        hands=list(self.hands(i)) if self.hands else [])
            i += 1

    def close(self) -> None:
        self.closed = True


def _hand(x: float = 0.5) -> HandObservation:
    lm = np.zeros((21, 3))
    lm[:, 0] = x + np.linspace(-0.05, 0.05, 21)
    lm[:, 1] = 0.5 + np.linspace(0.0, 0.1, 21)
    return HandObservation(lm, None, (640, 480))


class Recording:
    is_live = False
    fps = 30.0

    def __init__(self, n: int = 10) -> None:
        self.n = n

    def __iter__(self):
        for i in range(self.n):
            yield Frame(index=i, t=i / 30, image=None, hands=[_hand(0.3 + 0.02 * i)])

    def close(self) -> None:
        pass


@pytest.mark.parametrize("threaded", [False, True])
def test_camera_loss_keeps_frames_coming_and_recovers(threaded):
    clock = Clock(100.0)
    opened: list[Camera] = []
    tries = {"n": 0}

    def open_camera():
        tries["n"] += 1
        if tries["n"] == 1:
            cam = Camera(clock, fail_after=5)
        elif tries["n"] in (2, 3):
            raise OSError("cannot open camera 0")
        else:
            cam = Camera(clock)
        opened.append(cam)
        return cam

    feed = Feed(open_camera, live=True, retry=1.0, threaded=threaded, camera_thread=False, clock=clock,
                sleep=clock.sleep)
    frames = [feed.next() for _ in range(200)]
    feed.close()
    assert all(f is not None for f in frames)  # never ends: a kiosk does not exit on camera loss
    lost = [f for f in frames if f.notice]
    real = [f for f in frames if f.index >= 0]
    assert len(real) > 5 + 90  # the first 5 frames, then the second camera's frames
    assert lost and all("camera lost" in f.notice for f in lost)
    # Retries one second apart: open #2 at +1 s, #3 at +2 s, #4 (works) at +3 s -> ~90 lost frames.
    assert tries["n"] == 4
    assert 80 <= len(lost) <= 95
    assert feed.reconnects == 1
    assert opened[0].closed
    # Lost frames are paced at the nominal rate on the clock (no busy loop).
    ts = [f.t for f in lost]
    assert np.allclose(np.diff(ts), 1 / 30, atol=1e-6)
    # After recovery the frames come from the camera again, in order.
    after = real[5:]
    assert [f.index for f in after[:5]] == [0, 1, 2, 3, 4]


def test_a_file_source_that_breaks_is_an_error_not_a_reconnect():
    clock = Clock(100.0)
    feed = Feed(lambda: Camera(clock, fail_after=3), live=False, threaded=False, clock=clock,
                sleep=clock.sleep)
    for _ in range(3):
        assert feed.next() is not None
    with pytest.raises(OSError):
        feed.next()


def test_file_source_end_ends_the_feed():
    feed = Feed(lambda: Recording(4), threaded=True)
    got = []
    while (f := feed.next()) is not None:
        got.append(f)
    feed.close()
    assert [f.index for f in got] == [0, 1, 2, 3]
    assert all(len(f.hands) == 1 for f in got)


def test_attract_mode_after_quiet_spell_and_visitor_takes_over():
    clock = Clock(100.0)
    visitor_from = 30 * 25  # a hand appears 25 s in

    def hands(i):
        return [_hand(0.6)] if i >= visitor_from else []

    feed = Feed(lambda: Camera(clock, hands=hands), live=True, threaded=False, camera_thread=False,
                clock=clock, sleep=clock.sleep, open_attract=lambda: Recording(30), attract_after=20.0)
    frames = [feed.next() for _ in range(30 * 27)]
    feed.close()
    attract = [i for i, f in enumerate(frames) if f.attract]
    assert attract, "attract mode never started"
    assert attract[0] == pytest.approx(30 * 20, abs=2)  # after 20 s without a hand
    assert attract[-1] < visitor_from  # the visitor's first hand ends it
    assert frames[attract[0]].restart and frames[visitor_from].restart
    assert all(frames[i].hands for i in attract)  # the recording's hands drive the scene
    # The 30-frame recording loops: restarts every ~1 s while attract mode lasts.
    restarts = [i for i in attract if frames[i].restart]
    assert len(restarts) >= 4
    assert not frames[visitor_from].attract and frames[visitor_from].hands


def test_broken_attract_recording_turns_attract_off_without_stopping():
    clock = Clock(100.0)

    def bad():
        raise ValueError("demo.jsonl: line 3: not JSON")

    feed = Feed(lambda: Camera(clock), live=True, threaded=False, camera_thread=False, clock=clock,
                sleep=clock.sleep,
                open_attract=bad, attract_after=1.0)
    frames = [feed.next() for _ in range(90)]
    assert all(f is not None and not f.attract for f in frames)


def test_realtime_source_skips_stale_frames():
    clock = Clock(100.0)
    src = RealtimeSource(Recording(30), clock=clock, sleep=clock.sleep)
    got = []
    for f in src:
        got.append(f.index)
        clock.sleep(2.5 / 30)  # the consumer takes 2.5 frame periods per frame
    assert got[0] == 0 and got[-1] >= 27
    assert src.skipped > 10
    assert len(got) + src.skipped == 30


class StallingCamera:
    """A real-time camera (30 fps) that stops delivering for `stall` seconds after 10 frames,
    without raising: what a webcam driver does while it reconnects."""

    is_live = True
    fps = 30.0

    def __init__(self, stall: float) -> None:
        self.stall = stall
        self.closed = False

    def __iter__(self):
        import time

        for i in range(60):
            time.sleep(self.stall if i == 10 else 1 / 30)
            if self.closed:
                return
            yield Frame(index=i, t=time.monotonic(), image=None, hands=[])

    def close(self) -> None:
        self.closed = True


def test_a_stalled_camera_never_blocks_the_loop():
    import time

    feed = Feed(lambda: StallingCamera(0.8), live=True, threaded=False)
    got, gaps = [], []
    t_prev = time.monotonic()
    while len([f for f in got if f.index >= 0]) < 20:
        f = feed.next()
        now = time.monotonic()
        gaps.append(now - t_prev)
        t_prev = now
        got.append(f)
    feed.close()
    stalled = [f for f in got if f.index < 0]
    assert stalled and all(f.notice == "camera not responding" for f in stalled)
    # Frames kept coming during the 0.8 s stall, at most ~0.1 s apart.
    assert max(gaps[1:]) < 0.3
    assert feed.reconnects == 0  # short stall: the same camera carries on
    assert [f.index for f in got if f.index >= 0][:12] == list(range(12))


def test_a_camera_stalled_too_long_is_reopened():
    tries = {"n": 0}

    def open_camera():
        tries["n"] += 1
        return StallingCamera(30.0 if tries["n"] == 1 else 0.0)

    feed = Feed(open_camera, live=True, threaded=False, stall_after=0.5, retry=0.2)
    got = []
    while len([f for f in got if f.index >= 0]) < 25:
        got.append(feed.next())
    feed.close()
    assert tries["n"] == 2 and feed.reconnects == 1
    assert any(f.notice == "camera lost - reconnecting" for f in got)


def test_no_camera_at_boot_plays_attract_then_takes_up_a_camera_and_hands_back_when_unplugged():
    clock = Clock(100.0)
    tries: list[float] = []

    def plugged_in() -> bool:
        return 111.0 <= clock() < 116.0  # plugged in 11 s after boot, pulled out again 5 s later

    def open_camera():
        tries.append(clock())
        if not plugged_in():
            raise OSError("cannot open camera 0")
        # a visitor's hand from the camera's 60th frame; the cable goes after 150 frames
        return Camera(clock, fail_after=150, hands=lambda i: [_hand(0.6)] if i >= 60 else [])

    feed = Feed(open_camera, wait_for_camera=True, poll=3.0, retry=1.0, open_attract=lambda: Recording(30),
                attract_after=20.0, threaded=False, camera_thread=False, clock=clock, sleep=clock.sleep)
    frames = [feed.next() for _ in range(30 * 22)]
    feed.close()
    assert all(f is not None for f in frames)
    # At boot: attract mode at once (no 20 s wait), with the notice, driven by the recording.
    assert frames[0].attract and frames[0].hands and frames[0].notice == "camera not found - retrying"
    # Looked for the camera every 3 s until it was there (boot, +3, +6, +9, +12).
    found = next(i for i, t in enumerate(tries) if 111.0 <= t < 116.0)
    assert np.allclose(np.diff(tries[:found + 1]), 3.0, atol=0.05)
    cam = [i for i, f in enumerate(frames) if f.index >= 0]
    assert cam and frames[cam[0]].t == pytest.approx(112.0, abs=0.25)
    # The camera's frames drive attract until its visitor shows a hand, which ends attract mode.
    visitor = next(i for i in cam if frames[i].hands and not frames[i].attract)
    assert frames[visitor].restart and frames[visitor].index == 60
    assert all(frames[i].attract for i in cam if frames[i].index < 60)
    # Unplugged: back to attract mode at once, with the reconnect notice, retrying every second.
    gone = next(i for i in range(cam[-1] + 1, len(frames)))
    assert frames[gone].attract and frames[gone].restart
    assert frames[gone].notice == "camera lost - reconnecting"
    later = [t for t in tries if t > frames[cam[-1]].t]
    assert len(later) >= 3 and np.allclose(np.diff(later), 1.0, atol=0.05)
    assert feed.reconnects == 1


def test_a_camera_that_must_open_still_fails_at_boot():
    def open_camera():
        raise OSError("cannot open camera 3")

    with pytest.raises(OSError, match="camera 3"):
        Feed(open_camera, threaded=False)


def test_realtime_streams_a_long_file_without_holding_it():
    class Endless:
        """Frames made on demand: a 'file' far longer than memory could hold."""

        fps = 30.0
        made = 0

        def __iter__(self):
            i = 0
            while True:
                Endless.made += 1
                yield Frame(index=i, t=i / 30, image=np.zeros((4, 4, 3), np.uint8), hands=None)
                i += 1

        def close(self) -> None:
            pass

    clock = Clock(0.0)
    src = RealtimeSource(Endless(), clock=clock, sleep=clock.sleep)
    it = iter(src)
    got = []
    for _ in range(3000):
        f = next(it)
        got.append(f.index)
        clock.sleep(2 / 30)  # a loop at 15 fps: every other frame is dropped, as a camera's
    # Read as played (one frame ahead at most), not preloaded.
    assert Endless.made <= got[-1] + 2
    assert got[-1] == pytest.approx(6000, abs=3) and src.skipped == pytest.approx(3000, abs=3)
    assert all(b > a for a, b in zip(got, got[1:], strict=False))
