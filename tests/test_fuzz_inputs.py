"""Seeded fuzzing of everything a kiosk reads: recordings, scene files, videos, environment
images and a camera that misbehaves.

Every case must end in one of two ways: a clear one-line error (UserError and its kin, which the
CLI prints as `waterdrop: error: ...`), or frames that play (an odd frame is skipped). Any other
exception is a failure of the case. The seeds are fixed, so a failing case can be replayed: its
name carries the seed and the mutation.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from app import scene as scenes
from app import wiring
from app.errors import UserError
from app.feed import Feed

ROOT = Path(__file__).resolve().parent.parent
VISIT = ROOT / "recordings" / "visit_wave_drag_push.jsonl"
SCENE_FILES = [scenes.SCENE_DIR / "kiosk.toml", scenes.SCENE_DIR / "kiosk-cpu.toml"]


def _one_line_error(e: BaseException, case: str, names: str | None = None) -> None:
    msg = str(e)
    assert msg.strip(), f"{case}: empty error message"
    assert "\n" not in msg.strip(), f"{case}: error is not one line: {msg!r}"
    if names is not None:
        assert names in msg, f"{case}: the error does not name {names}: {msg!r}"


def _play(src) -> int:
    """Every frame of a file source through the loop's feed; returns the frame count."""
    feed = Feed(lambda: src, live=False, threaded=False)
    n = 0
    try:
        while feed.next() is not None:
            n += 1
    finally:
        feed.close()
    return n


def _open_and_play(path: Path, case: str) -> str:
    """'error' or 'played': the two outcomes a bad file may have."""
    try:
        src = wiring.open_source(str(path), check=True)
    except UserError as e:
        _one_line_error(e, case, names=path.name)
        return "error"
    try:
        _play(src)
    except (ValueError, OSError) as e:  # the CLI turns these into one line too (cmd_run.run_loop)
        _one_line_error(e, case, names=path.name)
        return "error"
    return "played"


# --- recordings --------------------------------------------------------------------------------

JUNK = [None, -1, 0, 1e308, -1e308, float("nan"), "x", "", [], [1, 2], {}, True, [[0.1] * 3] * 20,
        [[0.1] * 2] * 21, 2**70]


def _mutate_recording(lines: list[str], rng: np.random.Generator) -> tuple[str, bytes]:
    text = "".join(lines)
    kind = int(rng.integers(0, 7))
    if kind == 0:  # cut anywhere
        cut = int(rng.integers(0, len(text)))
        return f"cut@{cut}", text.encode()[:cut]
    if kind == 1:  # flip bytes
        b = bytearray(text.encode())
        for _ in range(int(rng.integers(1, 6))):
            b[int(rng.integers(0, len(b)))] = int(rng.integers(0, 256))
        return "flip", bytes(b)
    if kind == 2:  # drop, repeat or swap lines: gaps, duplicates, time going back, no header
        ls = list(lines)
        i, j = (int(v) for v in rng.integers(0, len(ls), 2))
        op = ("drop", "repeat", "swap")[int(rng.integers(0, 3))]
        if op == "drop":
            del ls[i]
        elif op == "repeat":
            ls.insert(i, ls[j])
        else:
            ls[i], ls[j] = ls[j], ls[i]
        return f"{op}{i},{j}", "".join(ls).encode()
    if kind == 3:  # a header field replaced
        h = json.loads(lines[0])
        key = ("format", "version", "fps", "image_size", "source")[int(rng.integers(0, 5))]
        h[key] = JUNK[int(rng.integers(0, len(JUNK)))]
        return f"header.{key}", (json.dumps(h) + "\n" + "".join(lines[1:])).encode()
    if kind == 4:  # a frame field replaced
        i = int(rng.integers(1, len(lines)))
        d = json.loads(lines[i])
        key = ("frame", "t", "hands")[int(rng.integers(0, 3))]
        d[key] = JUNK[int(rng.integers(0, len(JUNK)))]
        ls = list(lines)
        ls[i] = json.dumps(d) + "\n"
        return f"line{i + 1}.{key}", "".join(ls).encode()
    if kind == 5:  # a hand's field replaced
        i = next((k for k in range(1, len(lines)) if '"landmarks"' in lines[k]), 1)
        d = json.loads(lines[i])
        if d["hands"]:
            key = ("landmarks", "world", "score", "handedness")[int(rng.integers(0, 4))]
            d["hands"][0][key] = JUNK[int(rng.integers(0, len(JUNK)))]
        ls = list(lines)
        ls[i] = json.dumps(d) + "\n"
        return f"line{i + 1}.hand", "".join(ls).encode()
    # not text at all
    return "binary", bytes(rng.integers(0, 256, int(rng.integers(1, 4000)), dtype=np.uint8))


def test_fuzzed_recordings_are_one_line_errors_or_play(tmp_path):
    lines = VISIT.read_text().splitlines(keepends=True)[:40]
    rng = np.random.default_rng(12)
    outcomes: dict[str, int] = {}
    for k in range(240):
        name, data = _mutate_recording(lines, rng)
        p = tmp_path / f"r{k}.jsonl"
        p.write_bytes(data)
        got = _open_and_play(p, f"recording #{k} ({name})")
        outcomes[got] = outcomes.get(got, 0) + 1
    # Most mutations break the file; a few (a repeated line is not always a time step back, a
    # flipped byte in a name) leave it valid, and those must play.
    assert outcomes.get("error", 0) > 150, outcomes


# --- scene files -------------------------------------------------------------------------------


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, int | str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _toml(doc: dict) -> str:
    out = []
    for table, body in doc.items():
        if not isinstance(body, dict):
            out.append(f"{json.dumps(table)} = {_toml_value(body)}")
            continue
        out.append(f"[{table}]")
        for k, v in body.items():
            if isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for x in v:
                    out.append(f"[[{table}.{k}]]")
                    out += [f"{json.dumps(a)} = {_toml_value(b)}" for a, b in x.items()]
                out.append(f"[{table}]")
            else:
                out.append(f"{json.dumps(k)} = {_toml_value(v)}")
    return "\n".join(out) + "\n"


SCENE_JUNK = [-1, 0, 1e308, -1e308, float("nan"), float("inf"), "x", "", [], [1, 2], [1, "a", 3],
              [0.0, 0.0, 0.0], {}, {"a": 1}, True, 10**9, 0.5, [[1, 2, 3]]]


def _mutate_scene(doc: dict, text: str, rng: np.random.Generator) -> tuple[str, str]:
    import copy

    kind = int(rng.integers(0, 4))
    if kind == 0:
        cut = int(rng.integers(0, len(text)))
        return f"cut@{cut}", text[:cut]
    if kind == 1:
        b = list(text)
        for _ in range(int(rng.integers(1, 4))):
            b[int(rng.integers(0, len(b)))] = chr(int(rng.integers(32, 127)))
        return "flip", "".join(b)
    d = copy.deepcopy(doc)
    tables = [t for t in d if isinstance(d[t], dict) and d[t]]
    t = tables[int(rng.integers(0, len(tables)))]
    keys = list(d[t])
    key = keys[int(rng.integers(0, len(keys)))]
    if kind == 2:  # a value replaced by junk
        d[t][key] = SCENE_JUNK[int(rng.integers(0, len(SCENE_JUNK)))]
        return f"{t}.{key}=junk", _toml(d)
    # an unknown key, or a table replaced by a value
    if rng.random() < 0.5:
        d[t]["no_such_key"] = 1
        return f"{t}.no_such_key", _toml(d)
    d[t] = SCENE_JUNK[int(rng.integers(0, len(SCENE_JUNK)))]
    return f"{t}=value", _toml(d)


def test_fuzzed_scene_files_are_one_line_errors_or_load(tmp_path):
    import tomllib

    rng = np.random.default_rng(7)
    errors = 0
    total = 0
    for base in SCENE_FILES:
        text = base.read_text()
        doc = tomllib.loads(text)
        doc.get("scene", {}).pop("extends", None)
        if base.stem == "kiosk-cpu":  # make it whole, so mutations reach every table
            full = tomllib.loads((scenes.SCENE_DIR / "kiosk.toml").read_text())
            for t, body in doc.items():
                full.setdefault(t, {}).update(body) if isinstance(body, dict) else None
            doc = full
        for k in range(120):
            name, mutated = _mutate_scene(doc, _toml(doc) if k % 2 else text, rng)
            p = tmp_path / f"s{total}.toml"
            p.write_text(mutated)
            total += 1
            try:
                scenes.load(str(p))
            except UserError as e:  # SceneError is one
                _one_line_error(e, f"scene {base.name} #{k} ({name})", names=p.name)
                errors += 1
    assert total >= 200 and errors > 120, (total, errors)


# --- videos ------------------------------------------------------------------------------------


def _write_video(path: Path, frames: list[np.ndarray], fourcc: str = "MJPG", fps: float = 30.0,
                 color: bool = True) -> Path:
    import cv2

    h, w = frames[0].shape[:2] if frames else (48, 64)
    wr = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, (w, h), color)
    for f in frames:
        wr.write(f)
    wr.release()
    return path


def _gif_of_varying_sizes(path: Path) -> Path:
    from PIL import Image

    rng = np.random.default_rng(3)
    imgs = [Image.fromarray(rng.integers(0, 255, (h, w, 3), np.uint8)) for w, h in
            ((64, 48), (32, 20), (80, 60), (16, 16))]
    imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=40, loop=0, optimize=False)
    return path


def _odd_videos(d: Path) -> dict[str, Path]:
    rng = np.random.default_rng(5)

    def noise(h, w, n=3):
        return [rng.integers(0, 255, (h, w, 3), np.uint8) for _ in range(n)]

    good = _write_video(d / "good.avi", noise(48, 64, 10))
    mp4 = _write_video(d / "good.mp4", noise(48, 64, 10), "mp4v")
    raw = good.read_bytes()
    v: dict[str, Path] = {
        "zero frames": _write_video(d / "empty.avi", []),
        "one frame": _write_video(d / "one.avi", noise(48, 64, 1)),
        "huge frame": _write_video(d / "huge.avi", noise(3000, 4000, 1)),
        "tiny frames": _write_video(d / "tiny.avi", noise(8, 8, 3)),
        "odd size": _write_video(d / "odd.avi", noise(17, 33, 3)),
        "grey video": _write_video(d / "grey.avi", [f[:, :, 0] for f in noise(48, 64, 3)], color=False),
        "fps 0": _write_video(d / "fps0.avi", noise(48, 64, 3), fps=0.0),
        "fps 1000": _write_video(d / "fps1000.avi", noise(48, 64, 3), fps=1000.0),
        "gif of varying frame sizes": _gif_of_varying_sizes(d / "vary.gif"),
    }
    for name, data, fname in [
        ("mjpg avi named .mp4", raw, "wrong.mp4"), ("avi named .mkv", raw, "wrong.mkv"),
        ("truncated avi", raw[: len(raw) // 2], "half.avi"), ("avi header only", raw[:300], "head.avi"),
        ("truncated mp4", mp4.read_bytes()[: mp4.stat().st_size * 2 // 3], "cut.mp4"),
        ("empty file", b"", "zero.mp4"), ("random bytes mp4", rng.bytes(30000), "noise.mp4"),
        ("random bytes gif", b"GIF89a" + rng.bytes(5000), "noise.gif"),
        ("random bytes webm", rng.bytes(5000), "noise.webm"), ("text named .mov", b"hello\n" * 99, "t.mov"),
        ("png named .mp4", _png_bytes(), "pic.mp4"), ("video named .jsonl", raw, "video.jsonl"),
        ("flipped bytes avi", _flip(raw, rng), "flip.avi"),
    ]:
        (d / fname).write_bytes(data)
        v[name] = d / fname
    (d / "dir.mp4").mkdir()
    v["a folder named .mp4"] = d / "dir.mp4"
    return v


def _png_bytes() -> bytes:
    import cv2

    return cv2.imencode(".png", np.full((20, 20, 3), 128, np.uint8))[1].tobytes()


def _flip(raw: bytes, rng) -> bytes:
    b = bytearray(raw)
    for i in rng.integers(400, len(b), 200):
        b[int(i)] ^= 0xFF
    return bytes(b)


class CheckingTracker:
    """Stands in for MediaPipe and checks what it is handed: 8-bit BGR, 3 channels."""

    def __init__(self) -> None:
        self.pictures = 0

    def observe(self, frame):
        img = frame.image
        assert img is not None and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
        self.pictures += 1
        return []


def test_corrupt_and_odd_videos_are_one_line_errors_or_play(tmp_path):
    videos = _odd_videos(tmp_path)
    assert len(videos) >= 20
    outcomes = {}
    for name, path in videos.items():
        outcomes[name] = _open_and_play(path, name)
    assert outcomes["one frame"] == "played" and outcomes["huge frame"] == "played"
    for bad in ("zero frames", "empty file", "random bytes mp4", "text named .mov", "a folder named .mp4",
                "video named .jsonl", "avi header only"):
        assert outcomes[bad] == "error", (bad, outcomes)


def test_odd_videos_through_the_tracker_path(tmp_path):
    """The frames that do play reach the tracker as 8-bit BGR pictures (a grey video included)."""
    videos = _odd_videos(tmp_path)
    tracker = CheckingTracker()
    for name in ("grey video", "gif of varying frame sizes", "tiny frames", "odd size", "fps 0"):
        try:
            src = wiring.open_source(str(videos[name]), check=True)
        except UserError:
            continue
        feed = Feed(lambda s=src: s, tracker=tracker, live=False, threaded=False)
        while feed.next() is not None:
            pass
        feed.close()
    assert tracker.pictures >= 8


def test_bad_files_through_the_cli_leave_an_existing_output_untouched(tmp_path):
    videos = _odd_videos(tmp_path)
    out = tmp_path / "keep.mp4"
    out.write_bytes(b"an earlier recording")
    for name in ("random bytes mp4", "truncated mp4", "video named .jsonl"):
        r = subprocess.run([sys.executable, "-m", "app", "run", "--source", str(videos[name]),
                            "--out", str(out), "--force"], cwd=ROOT, capture_output=True, text=True,
                           timeout=60)
        err = r.stderr.strip().splitlines()
        assert r.returncode == 2, (name, r.stderr[-2000:])
        assert err and err[-1].startswith("waterdrop: error:") and "Traceback" not in r.stderr, name
        assert out.read_bytes() == b"an earlier recording", name
        assert not list(tmp_path.glob(".keep.partial*"))


# --- environment images ------------------------------------------------------------------------


def test_environment_images_that_are_not_images(tmp_path):
    from render.config import EnvironmentConfig, RenderConfigError
    from render.environment import load

    rng = np.random.default_rng(9)
    import cv2

    png = cv2.imencode(".png", rng.integers(0, 255, (64, 128, 3), np.uint8))[1].tobytes()
    bad = {
        "text.png": b"not an image\n", "zero.jpg": b"", "half.png": png[: len(png) // 2],
        "noise.hdr": rng.bytes(4000), "noise.exr": rng.bytes(4000), "header.png": png[:40],
    }
    for fname, data in bad.items():
        p = tmp_path / fname
        p.write_bytes(data)
        for cfg in (EnvironmentConfig(kind="equirect", files=(str(p),), resolution=64),
                    EnvironmentConfig(kind="cubemap", files=(str(p),) * 6, resolution=64)):
            with pytest.raises(RenderConfigError) as e:
                load(cfg)
            _one_line_error(e.value, fname)
    grey = tmp_path / "grey16.png"  # a valid picture of another kind: 16-bit grey
    cv2.imwrite(str(grey), rng.integers(0, 65535, (32, 64), np.uint16))
    env = load(EnvironmentConfig(kind="equirect", files=(str(grey),), resolution=64))
    assert env.shape == (32, 64, 3) and np.isfinite(env).all()


def test_a_scene_naming_a_broken_environment_image_is_one_line(tmp_path):
    img = tmp_path / "sky.png"
    img.write_text("this is text, not a picture")
    scene = tmp_path / "sky.toml"
    scene.write_text('[scene]\nextends = "kiosk-cpu"\n[environment]\nkind = "equirect"\nfile = "sky.png"\n')
    out = tmp_path / "o.mp4"
    r = subprocess.run([sys.executable, "-m", "app", "run", "--scene", str(scene), "--source", str(VISIT),
                        "--out", str(out), "--frames", "2"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.strip().splitlines()[-1].startswith("waterdrop: error:") and "sky.png" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


# --- a camera that misbehaves ------------------------------------------------------------------


class FakeCapture:
    """A cv2.VideoCapture stand-in at ~100 fps whose reads cycle through odd results: nothing,
    a failed read, grey, wrong-sized, 4-channel, float, empty and flat grey pictures."""

    def __init__(self, seed: int) -> None:
        rng = np.random.default_rng(seed)
        good = rng.integers(0, 255, (48, 64, 3), np.uint8)
        self.script = [
            (True, good), (True, None), (False, None), (True, good[:, :, 0]), (True, good[:10, :20]),
            (True, np.dstack([good, good[:, :, :1]])), (True, good.astype(np.float32)),
            (True, np.zeros((0, 0, 3), np.uint8)), (True, np.full((48, 64, 3), 128, np.uint8)),
            (True, rng.integers(0, 255, (480, 640, 3), np.uint8)), (True, good[:, :, :2]),
        ]
        self.i = 0

    def isOpened(self) -> bool:  # noqa: N802 - the cv2 name
        return True

    def set(self, *a) -> bool:
        return True

    def get(self, *a) -> float:
        return 30.0

    def read(self):
        time.sleep(0.01)
        ok, img = self.script[self.i % len(self.script)]
        self.i += 1
        return ok, (None if img is None else img.copy())

    def release(self) -> None:
        pass


def test_a_camera_giving_odd_frames_keeps_the_feed_going():
    from gestures.sources import WebcamSource

    tracker = CheckingTracker()
    cam = WebcamSource(0, capture=lambda i: FakeCapture(seed=11))
    feed = Feed(lambda: cam, tracker=tracker, live=True, threaded=False)
    frames = [feed.next() for _ in range(60)]
    feed.close()
    assert all(f is not None for f in frames)
    real = [f for f in frames if f.index >= 0]
    assert len(real) >= 20 and tracker.pictures >= 20
    assert all(f.image is None or (f.image.ndim == 3 and f.image.shape[2] == 3) for f in real)
    assert feed.reconnects == 0  # odd frames are skipped, not taken for a lost camera


@pytest.mark.skipif(os.environ.get("WATERDROP_FUZZ_LONG") is None, reason="set WATERDROP_FUZZ_LONG=1")
def test_more_seeds(tmp_path):
    """A longer run of the recording fuzzer for local use (not in CI)."""
    lines = VISIT.read_text().splitlines(keepends=True)[:40]
    for seed in range(100, 110):
        rng = np.random.default_rng(seed)
        for k in range(500):
            name, data = _mutate_recording(lines, rng)
            p = tmp_path / "r.jsonl"
            p.write_bytes(data)
            _open_and_play(p, f"seed {seed} #{k} ({name})")
