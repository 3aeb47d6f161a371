"""Bad input to the CLI: one clear line on stderr, a non-zero exit, and nothing written.

Each case runs the real command in a subprocess; every error is caught before Taichi starts or
a kernel compiles, so these are quick."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MEDIA = Path(os.environ.get("WATERDROP_MEDIA", ROOT.parent / "shared" / "media"))
WAVE = MEDIA / "derived" / "synth_wave_1p5hz.avi"

HEADER = ('{"format": "waterdrop-landmarks", "version": 1, "fps": 30.0, "source": "test", '
          '"image_size": [640, 480]}\n')
FRAME = '{"frame": %d, "t": %.4f, "hands": []}\n'


def cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def _recording(tmp_path: Path, body: str, name: str = "r.jsonl") -> str:
    p = tmp_path / name
    p.write_text(HEADER + body)
    return str(p)


def _cases(tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    """name -> (arguments, a fragment the error line must contain)."""
    garbage = tmp_path / "garbage.mp4"
    garbage.write_bytes(os.urandom(20000))
    good = _recording(tmp_path, "".join(FRAME % (i, i / 30) for i in range(5)), "good.jsonl")
    bad_json = _recording(tmp_path, FRAME % (0, 0.0) + "{not json\n", "bad.jsonl")
    cut = _recording(tmp_path, FRAME % (0, 0.0) + '{"frame": 1, "t": 0.03', "cut.jsonl")
    back = _recording(tmp_path, FRAME % (0, 0.5) + FRAME % (1, 0.1), "back.jsonl")
    no_header = tmp_path / "nohead.jsonl"
    no_header.write_text(FRAME % (0, 0.0))
    toml = tmp_path / "broken.toml"
    toml.write_text("[physics\nstiffness = 3\n")
    badkey = tmp_path / "badkey.toml"
    badkey.write_text('[scene]\nextends = "kiosk"\n[physics]\nstiffness = -1\n')
    exists = tmp_path / "exists.mp4"
    exists.write_bytes(b"keep me")
    out = str(tmp_path / "out.mp4")
    cases = {
        "missing source": (["run", "--source", str(tmp_path / "nope.mp4"), "--out", out], "not found"),
        "corrupt video": (["run", "--source", str(garbage), "--out", out], "cannot open video"),
        "not a video": (["run", "--source", str(toml), "--out", out], "unknown kind"),
        "malformed recording": (["run", "--source", bad_json, "--out", out], "line 3"),
        "truncated recording": (["run", "--source", cut, "--out", out], "line 3"),
        "time going back": (["run", "--source", back, "--out", out], "line 3"),
        "no header": (["run", "--source", str(no_header), "--out", out], "line 1"),
        "unknown scene": (["run", "--scene", "nosuch", "--source", good, "--out", out], "unknown scene"),
        "bad toml": (["run", "--scene", str(toml), "--source", good, "--out", out], "bad TOML"),
        "bad scene value": (["run", "--scene", str(badkey), "--source", good, "--out", out],
                            "physics.stiffness"),
        "unusable camera": (["run", "--source", "webcam:7", "--out", out], "camera 7"),
        "bad camera spec": (["run", "--source", "webcam:x", "--out", out], "webcam:N"),
        "output exists": (["run", "--source", good, "--out", str(exists)], "--force"),
        "output folder missing": (["run", "--source", good, "--out", str(tmp_path / "no" / "x.mp4")],
                                  "does not exist"),
        "output not mp4": (["run", "--source", good, "--out", str(tmp_path / "x.gif")], ".mp4"),
        "bad size": (["run", "--source", good, "--out", out, "--size", "big"], "WIDTHxHEIGHT"),
        "bad frames": (["run", "--source", good, "--out", out, "--frames", "0"], ">= 1"),
        "bad slow motion": (["run", "--source", good, "--out", out, "--slow-motion", "3"], "(0, 1]"),
        "render needs out": (["render", good], "--out"),
        "render from camera": (["render", "webcam:7", "--out", out], "camera 7"),
        "render bad recording": (["render", bad_json, "--out", out], "line 3"),
        "unknown command": (["fly"], "invalid choice"),
    }
    if WAVE.is_file():
        data = WAVE.read_bytes()
        cut_video = tmp_path / "cut.avi"
        cut_video.write_bytes(data[: len(data) // 2])
        cases["truncated video"] = (["run", "--source", str(cut_video), "--out", out], "truncated")
        cases["render truncated video"] = (["render", str(cut_video), "--out", out], "truncated")
    return cases


def test_each_bad_input_gives_one_line_and_nonzero_exit(tmp_path):
    failures = []
    for name, (args, fragment) in _cases(tmp_path).items():
        r = cli(*args)
        lines = [x for x in r.stderr.splitlines() if x.strip()]
        ok = (r.returncode != 0 and len(lines) == 1 and lines[0].startswith("waterdrop: error:")
              and fragment in lines[0] and "Traceback" not in r.stderr and r.stdout == "")
        if not ok:
            failures.append(f"{name}: rc={r.returncode} stderr={r.stderr.strip()!r}")
    assert not failures, "\n".join(failures)
    # Nothing partial written, and the existing file was left alone.
    assert not (tmp_path / "out.mp4").exists()
    assert not list(tmp_path.glob(".*partial*"))
    assert (tmp_path / "exists.mp4").read_bytes() == b"keep me"


@pytest.mark.parametrize("cmd", ["run", "render", "doctor", "record", "gestures", "validate", "bench"])
def test_every_command_has_help(cmd):
    r = cli(cmd, "--help")
    assert r.returncode == 0, r.stderr
    assert "usage:" in r.stdout


def test_doctor_reports_every_check_as_json(tmp_path):
    import json

    r = cli("doctor", "--json", "--out-dir", str(tmp_path), timeout=120)
    d = json.loads(r.stdout)
    rows = {row["check"]: row for row in d["checks"]}
    for name in ("python", "taichi", "mediapipe", "backend", "gpu", "camera", "display", "hand model",
                 "tracker", "scenes", "recording", "output", "kiosk"):
        assert name in rows, name
    assert rows["backend"]["ok"] and rows["hand model"]["ok"] and rows["output"]["ok"]
    assert rows["tracker"]["ok"]  # the scheduled tracker builds from the pinned wheel
    assert r.returncode == (0 if d["ok"] else 1)
    for row in d["checks"]:  # every failure comes with a hint
        assert row["ok"] or row["hint"], row
    lines = [x for x in r.stderr.splitlines() if x.startswith(("OK  ", "FAIL"))]
    assert len(lines) == len(d["checks"])
    bad = tmp_path / "missing"
    r2 = cli("doctor", "--out-dir", str(bad), timeout=120)
    assert r2.returncode == 1 and "FAIL  output" in r2.stderr


def test_render_progress_is_a_bar_on_a_terminal_and_plain_lines_elsewhere():
    import io

    from app.cmd_render import Progress

    log = io.StringIO()
    p = Progress(100, log, every=0.0, tty=False)
    for n in range(1, 101):
        p(n)
    p.end()
    text = log.getvalue()
    assert "\r" not in text and text.count("\n") == 100 and "render: 100/100 frames" in text
    term = io.StringIO()
    p = Progress(100, term, tty=True)
    for n in range(1, 101):
        p(n)
    p.end()
    assert term.getvalue().startswith("\rrender [") and term.getvalue().endswith("\n")
    assert "100/100" in term.getvalue()
    quiet = io.StringIO()
    p = Progress(100, quiet, tty=False)  # the default: a line every 5 s, none in a quick run
    for n in range(1, 101):
        p(n)
    p.end()
    assert quiet.getvalue() == ""


def test_which_runs_wait_for_their_camera():
    from app.cmd_run import camera_plan
    from app.errors import UserError

    assert camera_plan("auto", window=True, fullscreen=False) == ("webcam:0", True)
    assert camera_plan("webcam:2", window=True, fullscreen=True) == ("webcam:2", True)
    assert camera_plan("webcam:2", window=True, fullscreen=False) == ("webcam:2", False)
    assert camera_plan("clip.mp4", window=True, fullscreen=True) == ("clip.mp4", False)
    spec, wait = camera_plan("auto", window=False, fullscreen=False)  # headless: camera now, or the visit
    assert not wait and (spec == "webcam:0" or spec.endswith(".jsonl"))
    with pytest.raises(UserError, match="webcam:N"):
        camera_plan("webcam:x", window=True, fullscreen=True)
