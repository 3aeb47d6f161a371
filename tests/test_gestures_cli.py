"""`waterdrop gestures` and `waterdrop record` end to end (subprocess, like a user)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gestures import evaluate
from gestures.recording import read_recording

REPO = Path(__file__).resolve().parents[1]
RECORDING = REPO / "recordings" / "visit_wave_drag_push.jsonl"


def app(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "app", *map(str, args)], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout)


def json_events(stdout):
    lines = stdout.splitlines()
    evs = [json.loads(line) for line in lines]  # every stdout line is one JSON object
    for e in evs:
        assert set(e) >= {"t", "frame", "gesture", "state"}
    return evs


def test_gestures_json_on_shipped_recording():
    r = app("gestures", RECORDING, "--json")
    assert r.returncode == 0, r.stderr
    evs = json_events(r.stdout)
    assert [(e["gesture"], e["state"]) for e in evs] == [("wave", "engaged"), ("push", "released")]
    assert evs[0]["t"] < evs[1]["t"] and isinstance(evs[0]["frame"], int)
    assert app("gestures", RECORDING, "--json").stdout == r.stdout  # same input, same output


def test_gestures_json_on_a_composited_video(media, tmp_path):
    clip = evaluate.write_clip("visit_wave_drag_push", tmp_path / "visit.avi", media)
    r = app("gestures", clip, "--json")
    assert r.returncode == 0, r.stderr
    assert [e["gesture"] for e in json_events(r.stdout)] == ["wave", "push"]


@pytest.mark.parametrize("src, msg", [("missing.mp4", "not found"), ("README.md", "unknown kind"),
                                      ("webcam:abc", "webcam:N")])
def test_gestures_bad_source(src, msg):
    r = app("gestures", src, "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert msg in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_gestures_malformed_recording(tmp_path):
    bad = tmp_path / "bad.jsonl"
    lines = RECORDING.read_text().splitlines(keepends=True)
    bad.write_text("".join(lines[:10]) + lines[10][:40])
    r = app("gestures", bad, "--json")
    assert r.returncode == 2 and "line 11" in r.stderr and "Traceback" not in r.stderr


def test_record_video(media, tmp_path):
    import cv2

    out, vid = tmp_path / "push.jsonl", tmp_path / "push.mp4"
    src = media / "derived" / "synth_push_zoom1to2.2.avi"
    r = app("record", "--source", src, "--out", out, "--video", vid)
    assert r.returncode == 0, r.stderr
    header, frames = read_recording(out)
    assert header["image_size"] == [640, 480] and header["fps"] == 30.0 and len(frames) == 90
    assert all(len(f.hands) == 1 for f in frames)
    cap = cv2.VideoCapture(str(vid))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == 90
    assert sorted(p.name for p in tmp_path.iterdir()) == ["push.jsonl", "push.mp4"]  # no temp files left
    # the recording replays to the same gestures as tracking the video
    live, replay = app("gestures", src, "--json"), app("gestures", out, "--json")
    assert [e["gesture"] for e in json_events(live.stdout)] == ["push"]
    assert live.stdout == replay.stdout

    before = out.read_bytes()
    r = app("record", "--source", src, "--out", out, "--frames", 5)
    assert r.returncode == 2 and "--force" in r.stderr and out.read_bytes() == before
    r = app("record", "--source", src, "--out", out, "--frames", 5, "--force")
    assert r.returncode == 0 and len(read_recording(out)[1]) == 5


def test_record_bad_input(tmp_path):
    r = app("record", "--source", "missing.mp4", "--out", tmp_path / "x.jsonl")
    assert r.returncode == 2 and "not found" in r.stderr and not (tmp_path / "x.jsonl").exists()
    r = app("record", "--source", "missing.mp4", "--out", tmp_path / "x.txt")
    assert r.returncode == 2 and ".jsonl" in r.stderr
    r = app("record", "--source", "missing.mp4", "--out", tmp_path / "nofolder" / "x.jsonl")
    assert r.returncode == 2 and "does not exist" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_report_per_set_json(media, tmp_path):
    import os

    env = dict(os.environ, WATERDROP_GESTURE_CACHE=str(tmp_path))
    args = ["gestures", "--report", "--sets", "near,far", "--clips", "1", "--tracker", "plain",
            "--no-signers", "--workers", "1"]
    run = lambda *extra: subprocess.run([sys.executable, "-m", "app", *args, *extra], cwd=REPO,  # noqa: E731
                                        capture_output=True, text=True, timeout=300, env=env)
    r = run("--json")
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout)
    assert set(out["sets"]) == {"near", "far"} and out["seed"] == 3
    for row in out["sets"].values():
        assert row["clips"] == 1 and {"precision", "recall"} <= set(row["wave"])
        assert row["tracker_ms"]["mean"] > 0 and len(row["per_clip"]) == 1
    assert len(list(tmp_path.glob("clip-*.json"))) == 2  # landmarks cached outside the repository
    table = run()  # from the cache this time
    assert table.returncode == 0 and "| near | 1 |" in table.stdout and "| far | 1 |" in table.stdout
    pooled = run("--seeds", "3", "--json")  # a list of seeds: the same clips for seed 3 alone
    assert pooled.returncode == 0 and json.loads(pooled.stdout)["seeds"] == [3]


@pytest.mark.parametrize("extra, words", [(["--sets", "moon"], "unknown set moon"),
                                          (["--clips", "0"], "--clips"),
                                          (["--seeds", "seven"], "--seeds")])
def test_report_bad_arguments(extra, words):
    r = app("gestures", "--report", *extra)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1].startswith("waterdrop: error:")
    assert words in r.stderr
