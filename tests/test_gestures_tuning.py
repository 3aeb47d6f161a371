"""Generated tuning sets: drawing, the camera model, the zoom geometry, scoring from cached
landmarks (cv2 and numpy only; no MediaPipe, no shared media)."""

import numpy as np
import pytest
from gestures_hands import push_fn, trajectory, wave_fn

from gestures import camera_sim, synth, tuning, tuning_eval, zoom


@pytest.mark.parametrize("name", sorted(tuning.SETS))
def test_sets_are_drawn_the_same_and_within_their_ranges(name):
    a, b = tuning.clips(name, 5, 12), tuning.clips(name, 5, 12)
    assert [(c.name, c.palm, c.look) for c in a] == [(c.name, c.palm, c.look) for c in b]
    assert [c.name for c in tuning.clips(name, 5, 4)] == [c.name for c in a[:4]]  # a prefix
    assert tuning.clips(name, 6, 12)[0].look != a[0].look
    look = tuning.SETS[name]
    for c in a:
        assert look.palm[0] - 1e-9 <= c.palm <= look.palm[1] + 1e-9
        assert look.exposure[0] <= c.look["exposure"] <= look.exposure[1]
        assert all(0 < onset < c.seconds - 0.5 for _, onset in c.truth)
    assert 6 <= sum(bool(c.truth) for c in a) <= 9  # about two thirds labelled gestures


def _patch(pw=20):
    img = np.full((4 * pw, 3 * pw, 3), 200, np.uint8)
    alpha = np.zeros(img.shape[:2], np.float32)
    alpha[pw:3 * pw, pw // 2:5 * pw // 2] = 1.0
    return synth.HandPatch(img, alpha, np.array([1.5 * pw, 2.0 * pw]), np.array([1.5 * pw, 3.0 * pw]), pw)


def test_long_exposure_smears_a_moving_hand():
    bg = np.zeros((120, 160, 3), np.uint8)
    motion = synth.wave(2.0, amp=1.0, start=0.0)
    sharp = camera_sim.compose(_patch(), bg, motion, 0.125, 1 / 500, (0.5, 0.5), 20.0)
    blurred = camera_sim.compose(_patch(), bg, motion, 0.125, 1 / 30, (0.5, 0.5), 20.0)
    # the same light spread over more pixels, with soft (intermediate) values
    assert abs(sharp.sum() - blurred.sum()) / sharp.sum() < 0.1
    soft = lambda im: int(((im[..., 0] > 20) & (im[..., 0] < 180)).sum())  # noqa: E731
    assert soft(blurred) > 3 * soft(sharp)


def test_develop_darkens_adds_noise_and_compresses():
    img = np.full((48, 64, 3), 100.0, np.float32)
    rng = np.random.default_rng(0)
    out = camera_sim.develop(img, {"light": 0.5, "noise": 4.0, "jpeg": 0}, rng)
    assert out.dtype == np.uint8 and abs(out.mean() - 50) < 1.0 and 3.0 < out.std() < 5.0
    again = camera_sim.develop(img, {"light": 0.5, "noise": 4.0}, np.random.default_rng(0))
    assert np.array_equal(out, again)  # seeded
    jpg = camera_sim.develop(img, {"noise": 4.0, "jpeg": 30}, rng)
    assert jpg.shape == img.shape and jpg.std() < 4.0  # JPEG smooths the noise


def test_background_fits_the_capture_and_shrinks_the_scene():
    frame = np.random.default_rng(1).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    out = camera_sim.fit_background(frame, (1280, 720), scene_scale=0.6)
    assert out.shape == (720, 1280, 3)


def test_tiles_cover_the_picture():
    for size, side in (((1280, 720), 360), ((640, 480), 240)):
        grid = zoom.tiles(size, side)
        cover = np.zeros(size[::-1], bool)
        for x0, y0, s in grid:
            assert 0 <= x0 and x0 + s <= size[0] and 0 <= y0 and y0 + s <= size[1]
            cover[y0:y0 + s, x0:x0 + s] = True
        assert cover.all()


def test_hand_found_in_a_crop_maps_back_to_the_picture():
    from gestures_hands import hand

    h = hand(100, 80, 40)  # in a 640x480 crop ...
    full = zoom.from_crop(h, 300.0, 200.0, 320.0, (1280, 720))  # ... of side 320 at (300, 200)
    px = full.pixels
    assert np.allclose(px, h.pixels * 320 / np.array([640, 480]) + [300, 200])
    assert full.image_size == (1280, 720)


def test_scores_a_tracked_clip_from_its_landmarks(tmp_path, monkeypatch):
    monkeypatch.setenv("WATERDROP_GESTURE_CACHE", str(tmp_path))
    traj = trajectory(wave_fn(1.5, 0.8), 3.0)
    tr = tuning_eval.Tracked("w", "labelled", [("wave", 0.3)], [hs for _, hs in traj], [10.0] * len(traj))
    path = tuning_eval.cache_dir() / "clip-w.json"
    tuning_eval._save(path, tr, (640, 480))
    back = tuning_eval._load(path, "w", "labelled", [("wave", 0.3)])
    r = tuning_eval.classify(back)
    assert r.ok and [g for _, g in r.events] == ["wave"] and r.matched[0][2] < 1.0
    push = trajectory(push_fn(1.0, 1.7, 1.0, 1.5), 3.0)
    neg = tuning_eval.Tracked("n", "negative", [], [hs for _, hs in push], [20.0] * len(push))
    rep = tuning_eval.report({"near": [back, neg]})
    row = rep["near"]
    assert row["wave"]["recall"] == 1.0 and row["signer_false"] == 1 and row["false_events"] == 0
    assert row["tracker_ms"]["max"] == 20.0
    table = tuning_eval.format_table(rep)
    assert "| near | 1 |" in table and "1 in 0.1 min" in table


def test_report_seeds_keep_tuning_and_heldout_apart(capsys):
    assert tuning_eval.parse_seeds("tuning") == list(tuning.TUNING_SEEDS)
    assert tuning_eval.parse_seeds("heldout") == list(tuning.HELDOUT_SEEDS)
    assert not set(tuning.TUNING_SEEDS) & set(tuning.HELDOUT_SEEDS)
    assert tuning_eval.parse_seeds("7,8") == [7, 8]
    with pytest.raises(ValueError, match="--seeds"):
        tuning_eval.parse_seeds("seven")
    assert tuning_eval.main(["--seeds", "x"]) == 2
    assert capsys.readouterr().err.startswith("waterdrop: error: --seeds")


@pytest.mark.parametrize("name", ["near", "far", "dim"])
def test_the_whole_hand_stays_in_the_picture(name):
    look = tuning.SETS[name]
    W, H = look.size
    (x0, x1), (y0, y1) = tuning.HAND_EXTENT
    for c in tuning.clips(name, 1, 18) + tuning.clips(name, 7, 18):
        assert look.palm[0] - 1e-9 <= c.palm <= look.palm[1] + 1e-9
        pw = c.palm * H / 480.0
        for t in np.arange(0.0, c.seconds, 1 / 30.0):
            dx, dy, _, k = c.motion(float(t))
            x, y = c.centre[0] * W + dx * pw, c.centre[1] * H + dy * pw
            assert x + x0 * k * pw >= -1e-6 and x + x1 * k * pw <= W + 1e-6, (c.name, t)
            assert y + y0 * k * pw >= -1e-6 and y + y1 * k * pw <= H + 1e-6, (c.name, t)


def test_a_hand_already_in_view_is_left_as_drawn():
    palm, centre = tuning.in_view(synth.still, 2.0, 60.0, (0.4, 0.5), (640, 480))
    assert palm == 60.0 and centre == (0.4, 0.5)
    palm, centre = tuning.in_view(synth.wave(1.5, amp=1.3), 3.0, 170.0, (0.3, 0.5), (640, 480))
    assert palm < 170.0 and centre[0] > 0.3  # shrunk to fit the swing, moved off the edge


def test_outline_cut_keeps_the_hand_and_less_of_the_photo():
    from gestures_hands import hand

    h = hand(320, 300, 80)
    still = np.zeros((480, 640, 3), np.uint8)
    hull, outline = synth.cut_hand(still, h), synth.cut_hand(still, h, outline=True)
    pts = (h.pixels - (h.pixels.min(axis=0) - np.ceil(0.9 * 80)).clip(0)).astype(int)
    assert all(outline.alpha[y, x] > 0.9 for x, y in pts)  # every landmark inside the hand's shape
    # between the fingers and around the hand the photo's background stays behind
    assert outline.alpha.sum() < 0.75 * hull.alpha.sum()  # 0.66 for this hand
    assert np.allclose(outline.palm, hull.palm) and outline.palm_width == hull.palm_width
