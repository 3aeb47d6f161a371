"""Landmark recording format: round trip, atomic writes, clear errors (no MediaPipe)."""

import json
from pathlib import Path

import numpy as np
import pytest
from gestures_hands import hand

from gestures.recording import RecordingError, RecordingExists, RecordingWriter, read_recording
from gestures.sources import SourceError, open_source

REPO = Path(__file__).resolve().parents[1]


def write_sample(path, n=5, force=False):
    with RecordingWriter(path, fps=30.0, image_size=(640, 480), source="test", force=force) as w:
        for i in range(n):
            w.write(i, i / 30, [hand(300 + i, 240, 60)] if i % 2 == 0 else [])
    return path


def test_round_trip(tmp_path):
    p = write_sample(tmp_path / "r.jsonl")
    header, frames = read_recording(p)
    assert header["fps"] == 30.0 and header["image_size"] == [640, 480] and header["version"] == 1
    assert [f.index for f in frames] == list(range(5))
    assert [len(f.hands) for f in frames] == [1, 0, 1, 0, 1]
    h0 = hand(300, 240, 60)
    assert np.allclose(frames[0].hands[0].landmarks, h0.landmarks, atol=1e-5)
    assert frames[0].hands[0].palm_width == pytest.approx(h0.palm_width, rel=1e-3)
    assert frames[0].hands[0].world is not None and frames[0].image is None


# settled: the push grows from a settled first size further than from a first guess; creeping:
# no size before a creeping reading is a base for a push. A replay must give the events the
# tracking gave, so both flags are kept.
@pytest.mark.parametrize("flag", ["settled", "creeping"])
def test_a_hands_size_flags_replay_as_recorded(tmp_path, flag):
    h = hand(300, 240, 60)
    setattr(h, flag, True)
    with RecordingWriter(tmp_path / "s.jsonl", fps=30.0, image_size=(640, 480)) as w:
        w.write(0, 0.0, [h, hand(100, 240, 40)])
    _, frames = read_recording(tmp_path / "s.jsonl")
    assert [getattr(o, flag) for o in frames[0].hands] == [True, False]


def test_a_hands_look_back_readings_replay_as_recorded(tmp_path):
    # the push grows from the tracker's readings of the frames before a hand was found
    h = hand(300, 240, 60)
    h.before = ((0.1, 40.0, 1.1, 301.0, 241.0), (0.2, 50.0, 1.12, 300.5, 240.0))
    with RecordingWriter(tmp_path / "b.jsonl", fps=30.0, image_size=(640, 480)) as w:
        w.write(0, 0.3, [h, hand(100, 240, 40)])
    _, frames = read_recording(tmp_path / "b.jsonl")
    assert [o.before for o in frames[0].hands] == [h.before, ()]
    line = json.loads(lines_of(tmp_path / "b.jsonl")[1])
    line["hands"][0]["before"] = [[0.1, 40.0, 1.1]]
    bad = tmp_path / "bad.jsonl"
    bad.write_text(lines_of(tmp_path / "b.jsonl")[0] + json.dumps(line) + "\n")
    with pytest.raises(RecordingError, match=r"line 2: hands\[0\].before must be rows of 5 numbers"):
        read_recording(bad)


def test_never_overwrites_without_force(tmp_path):
    p = write_sample(tmp_path / "r.jsonl")
    before = p.read_bytes()
    with pytest.raises(RecordingExists):
        write_sample(p, n=2)
    assert p.read_bytes() == before
    write_sample(p, n=2, force=True)
    assert len(read_recording(p)[1]) == 2


def test_failed_write_leaves_nothing(tmp_path):
    p = tmp_path / "r.jsonl"
    with pytest.raises(RuntimeError):
        with RecordingWriter(p, fps=30.0, image_size=(640, 480)) as w:
            w.write(0, 0.0, [])
            raise RuntimeError("camera died")
    assert list(tmp_path.iterdir()) == []


def test_times_must_increase(tmp_path):
    p = tmp_path / "r.jsonl"
    with pytest.raises(ValueError), RecordingWriter(p, fps=30.0, image_size=(640, 480)) as w:
        w.write(0, 0.5, [])
        w.write(1, 0.5, [])
    assert not (tmp_path / "r.jsonl").exists()


def lines_of(p):
    return p.read_text().splitlines(keepends=True)


@pytest.mark.parametrize("damage, msg", [
    (lambda ls: ls[:3] + [ls[3][: len(ls[3]) // 2]], "line 4"),  # truncated mid-line
    (lambda ls: ls[:2] + ["{not json\n"] + ls[3:], "line 3"),
    (lambda ls: ["{\"format\": \"other\"}\n"] + ls[1:], "line 1"),
    (lambda ls: ls[:1] + [ls[2]] + [ls[1]] + ls[3:], "line 3"),  # time goes back
    (lambda ls: ls[:1] + [json.dumps({"frame": 0, "t": 0, "hands": [{"landmarks": [[0, 0, 0]] * 20}]})
                          + "\n"], "line 2"),
    (lambda ls: [], "line 1"),
])
def test_malformed_recording_names_the_line(tmp_path, damage, msg):
    p = write_sample(tmp_path / "r.jsonl")
    bad = tmp_path / "bad.jsonl"
    bad.write_text("".join(damage(lines_of(p))))
    with pytest.raises(RecordingError, match=msg):
        read_recording(bad)


def test_open_source_on_recording(tmp_path):
    p = write_sample(tmp_path / "r.jsonl")
    src = open_source(str(p))
    frames = list(src)
    assert src.fps == 30.0 and src.size == (640, 480) and not src.is_live
    assert frames[2].t == 2 / 30 and len(frames[2].hands) == 1


def test_open_source_errors(tmp_path):
    with pytest.raises(OSError):
        open_source(str(tmp_path / "missing.jsonl"))
    with pytest.raises(SourceError, match="not found"):
        open_source(str(tmp_path / "missing.mp4"))
    with pytest.raises(SourceError, match="webcam:N"):
        open_source("webcam:x")
    (tmp_path / "notes.txt").write_text("hi")
    with pytest.raises(SourceError, match="unknown kind"):
        open_source(str(tmp_path / "notes.txt"))


def test_shipped_recording_is_valid_and_small():
    recs = sorted((REPO / "recordings").glob("*.jsonl"))
    assert recs, "recordings/ ships at least one landmark recording"
    for p in recs:
        assert p.stat().st_size < 1_000_000
        header, frames = read_recording(p)
        assert len(frames) > 60 and sum(bool(f.hands) for f in frames) > 0.9 * len(frames)
