"""The kiosk's tracker choice (app.wiring.make_tracker) and the commands that use it."""

import logging

import pytest

from app import wiring
from app.errors import UserError


class FakeLandmarker:
    """Stands in for gestures.tracker.HandTracker: records what it was built with."""

    built: list[int] = []

    def __init__(self, num_hands: int = 2) -> None:
        FakeLandmarker.built.append(num_hands)
        self.num_hands, self.api = num_hands, "tasks"

    def close(self) -> None:
        pass


class BrokenScheduled:
    def __init__(self, *a, **kw) -> None:
        raise RuntimeError("no legacy graph runtime")


@pytest.fixture
def fakes(monkeypatch):
    import gestures.scheduled
    import gestures.tracker

    FakeLandmarker.built = []
    monkeypatch.setattr(gestures.tracker, "HandTracker", FakeLandmarker)
    monkeypatch.setattr(gestures.scheduled, "ScheduledTracker", BrokenScheduled)
    return FakeLandmarker


@pytest.mark.parametrize("hands", [1, 2])
def test_the_landmarker_is_the_fallback_with_the_scenes_hand_count(fakes, hands, caplog):
    with caplog.at_level(logging.WARNING, logger="waterdrop"):
        tr = wiring.make_tracker(hands)
    assert isinstance(tr, FakeLandmarker) and tr.num_hands == hands
    assert "scheduled hand tracker unavailable" in caplog.text and "no legacy graph runtime" in caplog.text


@pytest.mark.parametrize("hands", [1, 2])
def test_plain_asked_for_is_the_landmarker_without_a_warning(fakes, hands, caplog):
    with caplog.at_level(logging.WARNING, logger="waterdrop"):
        tr = wiring.make_tracker(hands, kind="plain")
    assert isinstance(tr, FakeLandmarker) and tr.num_hands == hands and caplog.text == ""


def test_no_tracker_at_all_is_one_user_error(fakes, monkeypatch):
    import gestures.tracker

    def broken(num_hands=2):
        raise RuntimeError("model file missing")

    monkeypatch.setattr(gestures.tracker, "HandTracker", broken)
    with pytest.raises(UserError, match="hand tracker unavailable: model file missing"):
        wiring.make_tracker()
    with pytest.raises(UserError, match="unknown tracker"):
        wiring.make_tracker(kind="zoom")


@pytest.mark.parametrize("hands", [1, 2])
def test_the_kiosk_tracks_with_the_scheduled_tracker(hands):
    pytest.importorskip("mediapipe")
    from gestures.scheduled import ScheduledTracker

    tr = wiring.make_tracker(hands)
    try:
        assert isinstance(tr, ScheduledTracker) and tr.api == "scheduled"
        # the same schedule whatever `hands` says (the one the tuning sets scored)
        assert (tr.extra_every, tr.detect_turns, tr.main_width) == (3, 2, 640)
    finally:
        tr.close()


def test_doctor_names_the_tracker_it_built(monkeypatch):
    from app import cmd_doctor

    class Named:
        api = "scheduled"

        def close(self) -> None:
            pass

    class Checks:
        def __init__(self) -> None:
            self.rows: list = []

        def add(self, name, ok, detail, *a, **kw) -> None:
            self.rows.append((name, ok, detail))

    monkeypatch.setattr(wiring, "make_tracker", lambda *a, **kw: Named())
    c = Checks()
    cmd_doctor.check_model(c)
    (name, ok, detail), (name2, ok2, _) = c.rows
    assert name == "hand model" and ok and detail.startswith("scheduled hand tracker built in")
    assert name2 == "tracker" and ok2
    Named.api = "tasks"
    c = Checks()
    cmd_doctor.check_model(c)
    assert c.rows[0][2].startswith("MediaPipe hand landmarker (tasks) built in")
    # the fallback still runs the kiosk, so the model check passes, but the tracker row says so
    assert c.rows[0][1] and c.rows[1][0] == "tracker" and not c.rows[1][1]
    assert "fell back" in c.rows[1][2]
