"""The kiosk without a camera, end to end: `run` in a real X window (Xvfb) with no camera at all
plays attract mode and keeps looking for one; `--realtime` streams a file longer than any
preload would hold. Small scene and picture, so both stay quick on two cores."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent

TINY_SCENE = """
[scene]
extends = "kiosk-cpu"
name = "kiosk-tiny"
[fluid]
spacing = 0.016
[kiosk]
camera_poll = 0.5
"""


def cli(*args: str, env: dict | None = None, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=env)


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> str:
    p = tmp_path_factory.mktemp("camera") / "tiny.toml"
    p.write_text(TINY_SCENE)
    return str(p)


@pytest.fixture()
def display():
    if not shutil.which("Xvfb"):
        pytest.skip("Xvfb is needed (apt-get install xvfb)")
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "320x240x24", "-nolisten", "tcp"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        disp = f":{xvfb.stdout.readline().strip()}"
        assert disp != ":", "Xvfb did not start"
        yield disp
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)


def _free_camera_index() -> int:
    return next(i for i in range(9, 64) if not Path(f"/dev/video{i}").exists())


def test_kiosk_without_a_camera_plays_attract_mode_and_keeps_looking(tmp_path, scene, display):
    idx = _free_camera_index()
    out = tmp_path / "kiosk.mp4"
    env = dict(os.environ, DISPLAY=display)
    # --fullscreen is the kiosk (the systemd unit): a named camera that is not there is waited for.
    r = cli("run", "--fullscreen", "--source", f"webcam:{idx}", "--scene", scene, "--size", "64x36",
            "--out", str(out), "--frames", "60", "--json", env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    s = json.loads(r.stdout)
    assert s["frames"] == 60 and s["resets"] == 0
    assert s["attract_frames"] == 60 and s["cameraless_frames"] == 60
    assert f"no camera (cannot open camera {idx}" in r.stderr and "attract mode on" in r.stderr
    assert "Traceback" not in r.stderr and "WARN:" not in r.stderr  # no OpenCV noise per poll
    assert out.is_file()
    # The same camera named without --fullscreen must open: one clear line, nothing written.
    r = cli("run", "--source", f"webcam:{idx}", "--scene", scene, "--out", str(tmp_path / "no.mp4"))
    assert r.returncode == 2 and r.stderr.strip().startswith("waterdrop: error:")
    assert f"camera {idx}" in r.stderr and not (tmp_path / "no.mp4").exists()


def test_realtime_streams_a_file_longer_than_any_preload(tmp_path, scene):
    import cv2

    clip = tmp_path / "long.avi"
    w = cv2.VideoWriter(str(clip), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (64, 48))
    assert w.isOpened()
    rng = np.random.default_rng(1)
    for _ in range(1200):  # 40 s; the old --realtime refused more than 900 frames
        w.write(rng.integers(0, 255, (48, 64, 3), np.uint8))
    w.release()
    out = tmp_path / "rt.mp4"
    r = cli("run", "--source", str(clip), "--realtime", "--scene", scene, "--size", "64x36",
            "--out", str(out), "--frames", "40", "--json", "--no-window")
    assert r.returncode == 0, r.stderr[-3000:]
    s = json.loads(r.stdout)
    assert s["frames"] == 40 and out.is_file()
