"""Kiosk behaviour with the real simulation: a camera lost mid-run (the loop keeps simulating and
rendering, shows a notice, and resumes), and a simulation failure (logged, scene reset, go on)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from app_fakes import Clock

from app import scene as scenes
from app import wiring
from app.feed import Feed
from app.loop import Kiosk
from app.pacing import Pacer
from gestures.interaction import Interaction
from gestures.types import Frame

ROOT = Path(__file__).resolve().parent.parent
RECORDING = ROOT / "recordings" / "visit_wave_drag_push.jsonl"

TINY = """
[scene]
extends = "kiosk-cpu"
name = "kiosk-tiny"
[fluid]
spacing = 0.016
[[fluid.cylinder]]
center = [0.0, 0.008, 0.0]
radius = 0.06
height = 0.1
"""


class Camera:
    """A live camera on the shared clock that raises after `fail_after` frames."""

    is_live = True
    fps = 30.0

    def __init__(self, clock: Clock, fail_after: int | None) -> None:
        self.clock, self.fail_after = clock, fail_after

    def __iter__(self):
        i = 0
        while self.fail_after is None or i < self.fail_after:
            self.clock.sleep(1 / 30)
            yield Frame(index=i, t=self.clock(), image=None, hands=[])
            i += 1
        raise OSError("camera unplugged")

    def close(self) -> None:
        pass


class HudSpy:
    def __init__(self) -> None:
        self.lines: list[list[str]] = []

    def __call__(self, img, lines, skeleton, hint, **inset):
        self.lines.append(list(lines))
        return img


class Picture:
    """Stands in for the renderer: one small image per frame (the HUD needs something to draw on)."""

    def frame(self, positions, container):
        assert np.isfinite(positions).all()
        return np.zeros((9, 16, 3), np.uint8)


def test_camera_loss_keeps_the_scene_running_and_recovers(tmp_path):
    import sim

    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    sc = scenes.load(str(path))
    fluid = sim.build(sc.physics())
    clock = Clock()
    tries = {"n": 0}

    def open_camera():
        tries["n"] += 1
        if tries["n"] == 1:
            return Camera(clock, fail_after=10)
        if tries["n"] == 2:
            raise OSError("cannot open camera 0")
        return Camera(clock, fail_after=None)

    feed = Feed(open_camera, live=True, retry=1.0, threaded=False, camera_thread=False, clock=clock,
                sleep=clock.sleep)
    hud = HudSpy()
    kiosk = Kiosk(fluid=fluid, feed=feed, make_interaction=lambda: Interaction(sc.control_mapping()),
                  pacer=Pacer(fps=30.0, fixed=1.0), renderer=Picture(), hud=hud, clock=clock,
                  sleep=clock.sleep)
    summary = kiosk.run(frames=120)
    assert summary.frames == 120 and summary.reconnects == 1 and summary.resets == 0
    lost = [r for r in summary.records if r.index < 0]
    assert 50 <= len(lost) <= 65  # ~2 s of empty frames: one failed retry, then the camera is back
    # The water kept moving in simulated time while the camera was gone, at the nominal rate.
    assert summary.sim_time > 3.5
    assert all(b.sim_time > a.sim_time for a, b in zip(summary.records, summary.records[1:], strict=False))
    assert any("camera lost" in line for lines in hud.lines for line in lines)
    assert not any("camera lost" in line for line in hud.lines[-1])  # resumed: notice gone
    assert summary.records[-1].index >= 0


def test_simulation_failure_resets_the_scene_and_the_loop_goes_on(tmp_path, caplog):
    import sim

    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    sc = scenes.load(str(path))
    fluid = sim.build(sc.physics())
    feed = Feed(lambda: wiring.open_source(str(RECORDING)), threaded=False)
    hit = {}

    def blow_up(frame: int) -> None:
        # At frame 5 every particle is flung at 10 km/s: no stable time step exists, and sim
        # must raise SimError on the next advance.
        if frame == 5:
            st = fluid.state()
            rng = np.random.default_rng(1)
            x = st.positions + rng.normal(size=st.positions.shape) * 1e-5  # set_particles wants them apart
            fluid.set_particles(x, rng.normal(size=st.positions.shape) * 1e4)
            hit["t"] = st.time

    kiosk = Kiosk(fluid=fluid, feed=feed, make_interaction=lambda: Interaction(sc.control_mapping()),
                  pacer=Pacer(fps=feed.fps, fixed=1.0), renderer=Picture(), on_frame=blow_up)
    with caplog.at_level("ERROR", logger="waterdrop.loop"):
        summary = kiosk.run(frames=20)
    assert summary.frames == 20 and summary.resets == 1  # every frame made it out
    assert any("simulation failed" in r.message and "scene reset" in r.message for r in caplog.records)
    st = fluid.state()
    assert np.isfinite(st.positions).all() and np.abs(st.velocities).max() < 5.0  # a calm, fresh scene
    assert st.time < 20 / 30  # the clock restarted with the scene


def test_attract_mode_plays_the_bundled_visit_and_moves_the_glass(tmp_path):
    import sim
    from app.loop import ContainerDrive

    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    sc = scenes.load(str(path))
    assert scenes.load("kiosk").kiosk.attract_recording == RECORDING
    fluid = sim.build(sc.physics())
    clock = Clock()
    feed = Feed(lambda: Camera(clock, fail_after=None), live=True, threaded=False, camera_thread=False,
                clock=clock, sleep=clock.sleep, open_attract=lambda: wiring.open_source(str(RECORDING)),
                attract_after=1.0)
    kiosk = Kiosk(fluid=fluid, feed=feed, make_interaction=lambda: Interaction(sc.control_mapping()),
                  pacer=Pacer(fps=30.0, fixed=0.25), renderer=Picture(), clock=clock, sleep=clock.sleep,
                  drive=ContainerDrive(sc.kiosk.container_max_speed, sc.kiosk.container_max_accel))
    summary = kiosk.run(frames=30 * 5)
    recs = summary.records
    first = next(i for i, r in enumerate(recs) if r.attract)
    assert 25 <= first <= 35  # nobody there for 1 s
    assert not any(r.state == "engaged" for r in recs[:first])
    engaged = [r for r in recs[first:] if r.state == "engaged"]
    assert engaged, "the recorded wave did not engage"
    xs = [r.container[0] for r in engaged]
    assert max(xs) - min(xs) > 0.005  # the recorded hand dragged the glass


class RecordedCamera:
    """A live camera at 30 fps in real time whose frames carry an image; the hands that a
    tracker finds in frame k are those of the bundled visit's frame k (see VisitTracker)."""

    is_live = True
    fps = 30.0

    def __init__(self, n: int) -> None:
        self.n = n
        self.closed = False

    def __iter__(self):
        import time

        t0 = time.monotonic()
        for i in range(self.n):
            due = t0 + i / 30
            time.sleep(max(0.0, due - time.monotonic()))
            if self.closed:
                return
            yield Frame(index=i, t=due, image=np.zeros((4, 4, 3), np.uint8))

    def close(self) -> None:
        self.closed = True


class VisitTracker:
    def __init__(self) -> None:
        from gestures.recording import read_recording

        self.frames = read_recording(RECORDING)[1]
        self.calls = 0

    def observe(self, frame):
        self.calls += 1
        return self.frames[frame.index].hands


class SlowPicture(Picture):
    def frame(self, positions, container):
        import time

        time.sleep(0.08)  # a loop slower than the camera: most camera frames are dropped
        return super().frame(positions, container)


def test_a_slow_loop_still_classifies_every_camera_frame(tmp_path):
    import sim

    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    sc = scenes.load(str(path))
    fluid = sim.build(sc.physics())
    fluid.advance(1 / 30)  # compile now: a first frame seconds late would age the dropped frames out
    fluid.reset()
    tracker = VisitTracker()
    updates = []

    class Counting(Interaction):
        def update(self, t, hands, frame=None):
            updates.append(t)
            return super().update(t, hands, frame)

    feed = Feed(lambda: RecordedCamera(len(tracker.frames)), tracker=tracker, live=True, threaded=False)
    kiosk = Kiosk(fluid=fluid, feed=feed, make_interaction=lambda: Counting(sc.control_mapping()),
                  pacer=Pacer(fps=30.0, fixed=0.1), renderer=SlowPicture())
    summary = kiosk.run(frames=40)
    shown = [r for r in summary.records if r.index >= 0]
    last = shown[-1].index
    assert summary.dropped > 40  # the loop showed fewer than half of the camera's frames
    # ... but the classifiers saw every one, in time order (plus one empty update for each frame
    # made while the camera was late, if the machine is busy).
    late = len(summary.records) - len(shown)
    assert len(updates) == last + 1 + late
    assert all(b > a for a, b in zip(updates, updates[1:], strict=False))
    assert tracker.calls >= last + 1
    assert any("wave" in r.events for r in summary.records)  # the visit's wave at 1.3 s
