"""Tracker and classifiers on real footage from the shared media (MediaPipe; skipped without media).

`pytest tests/test_gestures_media.py -rP` prints the per-clip table with precision, recall and
latency (the same as `python -m app gestures --report`).
"""

import json
import os

import numpy as np
import pytest

from gestures import evaluate


@pytest.fixture(scope="module")
def results(media):
    # two processes: the tracker runs on one core, so the clips take half the time on two
    return {r.name: r for r in evaluate.evaluate(media, workers=min(2, os.cpu_count() or 1))}


def test_tracker_matches_mediapipe_reference(media):
    from gestures.sources import open_source
    from gestures.tracker import HandTracker

    ref = np.array(json.loads((media / "clips" / "tfjs__asl_hand.full.json").read_text()))
    errs = []
    clip = media / "clips" / "tfjs__asl_hand.25fps.mp4"
    with open_source(str(clip)) as src, HandTracker(num_hands=1) as tr:
        assert tr.api == "tasks"
        for fr in src:
            hands = tr.observe(fr)
            assert len(hands) == 1, f"frame {fr.index}: {len(hands)} hands"
            errs.append(np.linalg.norm(hands[0].pixels - ref[fr.index, :, :2], axis=1))
    errs = np.array(errs)
    print(f"tracker vs tfjs reference: {errs.shape[0]} frames, mean {errs.mean():.3f} px, "
          f"p95 {np.percentile(errs, 95):.3f} px, max {errs.max():.2f} px")
    assert errs.shape[0] == ref.shape[0]
    assert errs.mean() <= 1.0


def test_tracker_is_deterministic(media):
    from gestures.sources import open_source
    from gestures.tracker import HandTracker

    def landmarks():
        with open_source(str(media / "derived" / "synth_wave_1p5hz.avi")) as src, HandTracker() as tr:
            frames = [fr for fr, _ in zip(src, range(20), strict=False)]
            return [np.concatenate([h.landmarks for h in tr.observe(fr)]) for fr in frames]

    a, b = landmarks(), landmarks()
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_derived_clips(results):
    wave, push = results["synth_wave_1p5hz.avi"], results["synth_push_zoom1to2.2.avi"]
    assert [g for _, g in wave.events] == ["wave"]
    assert [g for _, g in push.events] == ["push"]
    assert wave.frames_with_hand == wave.frames and push.frames_with_hand == push.frames


def test_real_push(results):
    r = results["mps__hand_landmarker_android_test_video.mp4"]
    assert [g for _, g in r.events] == ["push"] and r.ok, r.events


def test_asl_negatives(results):
    neg = [r for r in results.values() if r.kind == "negative"]
    assert len(neg) == 19
    fired = [(r.name, r.events) for r in neg if r.events]
    assert sum(len(e) for _, e in fired) <= 1, fired


def test_composited_clips(results):
    syn = [r for r in results.values() if r.kind == "synthetic"]
    wrong = [(r.name, r.events, r.truth) for r in syn if not r.ok]
    assert not wrong, wrong


def test_report(results):
    rs = list(results.values())
    print("\n" + evaluate.format_report(rs))
    s = evaluate.summary(rs)
    assert s["wave"]["recall"] >= 0.9 and s["wave"]["precision"] >= 0.9
    assert s["push"]["recall"] >= 0.9 and s["push"]["precision"] >= 0.9
    assert s["wave"]["latency_max_s"] < 2.5 and s["push"]["latency_max_s"] < 1.2


def test_legacy_fallback_agrees_with_tasks(media):
    from gestures.sources import open_source
    from gestures.tracker import HandTracker

    def track(prefer):
        with open_source(str(media / "derived" / "synth_wave_1p5hz.avi")) as src, \
                HandTracker(prefer=prefer) as tr:
            frames = [fr for fr, _ in zip(src, range(30), strict=False)]
            return tr.api, [tr.observe(fr) for fr in frames]

    (api_l, legacy), (api_t, tasks) = track("legacy"), track("tasks")
    assert (api_l, api_t) == ("legacy", "tasks")
    for a, b in zip(legacy, tasks, strict=True):
        assert len(a) == len(b) == 1
        assert a[0].handedness == b[0].handedness  # legacy labels are swapped to the Tasks convention
        assert np.abs(a[0].pixels - b[0].pixels).mean() < 3.0


def test_zoom_finds_a_far_hand(media):
    """A still open hand of 12 px (at 640x480; 18 px in the 1280x720 picture), a signer behind it:
    the main landmarker alone never finds it; the small-hand finder does, in a scan, and follows
    it at the right place (until the main landmarker finds the signer's larger hand again)."""
    from gestures import synth, tuning, tuning_eval
    from gestures.zoom import ZoomTracker

    look = {"exposure": 1 / 250, "light": 1.0, "noise": 1.0, "jpeg": 0, "defocus": 0.0}
    clip = tuning.TuningClip("small", tuning.OPEN_STILLS[0], "intelsv__asl_please.mkv", synth.still, 2.0,
                             [], 12.0, (0.3, 0.45), look=look, seed=1)
    frames = tuning.render_clip(clip, "far", media, tuning_eval._patch(media, clip.still))
    centre, pw = np.array(clip.centre) * (1280, 720), 12.0 * 720 / 480

    def found(tracker):
        hits = 0
        for i, img in enumerate(frames):
            hands = tracker.observe_image(img, i / 30.0)
            hits += any(np.linalg.norm(h.palm_center_px - centre) < pw for h in hands)
        tracker.close()
        return hits

    plain = found(tuning_eval.make_tracker("plain", 1))
    z = ZoomTracker(num_hands=1)
    zoomed, modes = found(z), dict(z.stats)
    print(f"far still hand, palm {pw:.0f} px at 1280x720: main landmarker {plain}/{len(frames)} "
          f"frames, with the small-hand finder {zoomed}/{len(frames)}, modes {modes}")
    assert plain == 0 and zoomed >= 8 and modes["follow"] >= 8
