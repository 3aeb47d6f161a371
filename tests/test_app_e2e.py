"""End to end on real footage: the `run` command, headless and in a real X window.

The clip is the two semi-synthetic clips of ../shared/media/derived (a real photograph of an open
hand, waved at 1.5 Hz for 3 s, then pushed towards the camera: zoom 1.0 -> 2.2 between 3.5 s and
5.5 s) joined losslessly. The scene is the CPU kiosk with coarser water, rendered small, so the
whole file stays quick on two cores.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
MEDIA = Path(os.environ.get("WATERDROP_MEDIA", ROOT.parent / "shared" / "media"))
WAVE = MEDIA / "derived" / "synth_wave_1p5hz.avi"
PUSH = MEDIA / "derived" / "synth_push_zoom1to2.2.avi"

pytestmark = pytest.mark.skipif(not (WAVE.is_file() and PUSH.is_file()),
                                reason=f"hand media not found under {MEDIA} (set WATERDROP_MEDIA)")

TINY_SCENE = """
[scene]
extends = "kiosk-cpu"
name = "kiosk-test"
accepted_density_error = 0.12
[fluid]
spacing = 0.014
[[fluid.cylinder]]
center = [0.0, 0.007, 0.0]
radius = 0.063
height = 0.12
"""


def cli(*args: str, timeout: float = 240, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=env)


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("e2e")


@pytest.fixture(scope="module")
def scene_file(work) -> str:
    p = work / "kiosk-test.toml"
    p.write_text(TINY_SCENE)
    return str(p)


@pytest.fixture(scope="module")
def clip(work) -> Path:
    """wave clip + push clip as one lossless video (FFV1), 180 frames at 30 fps."""
    import cv2

    out = work / "wave_then_push.avi"
    w = None
    for src in (WAVE, PUSH):
        cap = cv2.VideoCapture(str(src))
        while True:
            ok, img = cap.read()
            if not ok:
                break
            if w is None:
                size = (img.shape[1], img.shape[0])
                w = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"FFV1"), 30.0, size)
                assert w.isOpened()
            w.write(img)
        cap.release()
    w.release()
    return out


@pytest.fixture(scope="module")
def recording(work) -> Path:
    """A landmark recording of the wave clip's hand (tracked once here with MediaPipe)."""
    from gestures.recording import RecordingWriter
    from gestures.sources import open_source
    from gestures.tracker import HandTracker

    out = work / "wave.jsonl"
    src = open_source(str(WAVE))
    with HandTracker() as tr, RecordingWriter(out, src.fps, src.size, source=WAVE.name) as rec:
        for fr in src:
            rec.write(fr.index, fr.t, tr.observe(fr))
    src.close()
    return out


def _summary(r: subprocess.CompletedProcess) -> dict:
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


def test_wave_then_push_headless_to_mp4(work, clip, scene_file):
    import cv2

    out = work / "kiosk.mp4"
    r = cli("run", "--scene", scene_file, "--source", str(clip), "--out", str(out), "--size", "96x54",
            "--slow-motion", "0.5", "--json", "--no-window")
    s = _summary(r)
    assert s["frames"] == 180 and s["resets"] == 0 and s["dropped"] == 0
    assert s["slow_motion_mean"] == 0.5
    assert s["sim_time"] == pytest.approx(180 / 30 * 0.5, rel=1e-6)
    # IDLE -> ENGAGED (wave) -> RELEASED (push) -> IDLE, at the clip's times.
    states = [run["state"] for run in s["states"]]
    assert states == ["idle", "engaged", "released", "idle"], s["states"]
    ev = {e["gesture"]: e for e in s["events"]}
    assert set(ev) == {"wave", "push"} and len(s["events"]) == 2, s["events"]
    assert 0.6 <= ev["wave"]["t"] <= 2.9  # waving 0-3 s; >= 1.5 cycles needed first
    assert 3.5 <= ev["push"]["t"] <= 5.6  # the zoom ramp runs 3.5-5.5 s
    assert ev["wave"]["state"] == "engaged" and ev["push"]["state"] == "released"
    runs = {run["state"]: run for run in s["states"]}
    assert s["states"][0]["container_travel"] == 0.0  # nobody engaged: the glass stays put
    assert runs["engaged"]["container_travel"] > 0.02  # the glass followed the waving hand (m)
    # The density error stays inside what the scene accepts.
    assert 0.0 < s["density_error_peak"] <= s["accepted_density_error"]
    # The mp4: 180 frames at the requested size, readable, not blank.
    cap = cv2.VideoCapture(str(out))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    frames = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        frames.append(img)
    cap.release()
    assert n == 180 and len(frames) == 180
    assert frames[0].shape == (54, 96, 3)
    assert float(np.std(frames[-1])) > 10.0
    assert not list(work.glob(".*partial*"))


def test_same_recording_replayed_twice_gives_identical_states(work, recording, scene_file):
    states = []
    log = work / "kiosk.log"
    for i in range(2):
        npz = work / f"state{i}.npz"
        r = cli("run", "--scene", scene_file, "--source", str(recording), "--out", str(work / f"det{i}.mp4"),
                "--size", "64x36", "--frames", "50", "--json", "--save-state", str(npz), "--no-window",
                "--log", str(log))
        s = _summary(r)
        assert s["frames"] == 50
        states.append(dict(np.load(npz)))
    # --log: both runs appended to the log file, as well as to stderr.
    text = log.read_text()
    assert text.count("done: 50 frames") == 2 and "wave -> engaged" in text
    a, b = states
    assert a["positions"].shape[0] > 300
    for key in ("positions", "velocities", "densities", "container_position", "time"):
        assert np.array_equal(a[key], b[key]), key
    # The glass was dragged (the wave engages at ~1 s): the run exercised the control path.
    assert np.linalg.norm(a["container_position"]) > 0.005


@pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("import")),
                    reason="Xvfb and ImageMagick's import are needed (apt-get install xvfb imagemagick)")
def test_window_under_xvfb_shows_the_water(work, recording, scene_file):
    import cv2

    # -displayfd: the server picks a free display number and writes it to our pipe when ready.
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "640x480x24", "-nolisten", "tcp"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        disp = f":{xvfb.stdout.readline().strip()}"
        assert disp != ":", "Xvfb did not start"
        env = dict(os.environ, DISPLAY=disp)
        video = work / "window.mp4"
        proc = subprocess.Popen(
            [sys.executable, "-m", "app", "run", "--scene", scene_file, "--source", str(recording),
             "--window", "--window-size", "320x180", "--size", "160x90", "--out", str(video),
             "--frames", "90"], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        shot = work / "shot.png"
        # Wait for the first frame on screen (the log says the loop is running), then grab the screen.
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None:
            if video.with_name(".window.partial.mp4").exists():
                break
            time.sleep(0.1)
        time.sleep(1.0)
        subprocess.run(["import", "-display", disp, "-window", "root", str(shot)], check=True, timeout=30)
        _, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, err[-3000:]
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
    screen = cv2.imread(str(shot))
    assert screen is not None and screen.shape[:2] == (480, 640)
    win = screen[:180, :320].astype(np.float32)
    assert float(win.std()) > 15.0, "the window is blank"
    assert float((win.max(axis=2) < 10).mean()) < 0.1, "the window is mostly black"
    # What is on screen is one of the rendered frames (the same frames went to the mp4). Both are
    # blurred first: the mp4's compression of the studio table's checker is not the difference
    # this looks for.
    cap = cv2.VideoCapture(str(video))
    diffs = []
    soft = cv2.GaussianBlur(win, (7, 7), 0)
    while True:
        ok, img = cap.read()
        if not ok:
            break
        up = cv2.resize(img, (320, 180), interpolation=cv2.INTER_LINEAR).astype(np.float32)
        diffs.append(float(np.abs(cv2.GaussianBlur(up, (7, 7), 0) - soft).mean()))
    cap.release()
    assert len(diffs) == 90
    assert min(diffs) < 12.0, f"screen does not match any rendered frame (best mean diff {min(diffs):.1f})"
