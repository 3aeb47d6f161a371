"""Scene files: every bundled scene loads; each kind of bad file fails with the file and key named.

Pure Python: nothing here starts Taichi or MediaPipe.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from app import scene
from app.scene import SceneError


def test_every_bundled_scene_loads_and_hands_its_tables_to_the_parts():
    names = scene.available()
    for required in ("glass", "cube", "drops", "kiosk"):
        assert required in names
    for n in names:
        s = scene.load(n)
        cfg = s.physics()
        assert cfg.spacing > 0 and cfg.shapes, n
        assert 0 < s.accepted_density_error <= 0.25, n
        s.render_config()
        s.control_mapping()


def test_cpu_variant_is_chosen_only_without_gpu():
    assert scene.load("kiosk", gpu=True).name == "kiosk"
    cpu = scene.load("kiosk", gpu=False)
    assert cpu.name == "kiosk-cpu"
    assert cpu.cpu_variant is None  # a variant has no variant of its own
    gpu_cfg, cpu_cfg = scene.load("kiosk").physics(), cpu.physics()
    assert cpu_cfg.spacing > gpu_cfg.spacing
    assert cpu.render_config().width < scene.load("kiosk").render_config().width
    # extends: the variant keeps what it does not override
    assert cpu_cfg.container.kind == "glass"
    assert cpu.kiosk.attract_after == scene.load("kiosk").kiosk.attract_after


def _particles(cfg) -> int:
    """How many particles the scene seeds (numpy only)."""
    from sim.seeding import seed

    return len(seed(cfg)[0])


def test_kiosk_cpu_is_sized_for_a_small_cpu_and_glass_for_a_gpu():
    cpu = scene.load("kiosk-cpu").physics()
    assert 500 <= _particles(cpu) <= 3000
    assert 25.0 <= cpu.stiffness <= 100.0
    assert 9_500 <= _particles(scene.load("glass").physics()) <= 11_000


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text, where", [
    ("[physics\nstiffness = 1", "bad TOML"),
    ("[physics]\nstiffness = -3\n", "physics.stiffness"),
    ("[physics]\nstifness = 3\n", "physics.stifness"),
    ("[fluid]\nspacing = \"x\"\n", "fluid.spacing"),
    ("[render]\nwidth = 3\n", "render.width"),
    ("[camera]\nfov = 500\n", "camera.fov"),
    ("[gestures]\nmax_speed = 0\n", "gestures.max_speed"),
    ("[gestures]\nspeed = 1\n", "gestures.speed"),
    ("[kiosk]\nattract_after = -1\n", "kiosk.attract_after"),
    ("[kiosk]\nslow_motion = 2.0\n", "kiosk.slow_motion"),
    ("[kiosk]\nwhat = 1\n", "kiosk.what"),
    ("[scene]\naccepted_density_error = 3\n", "scene.accepted_density_error"),
    ("[scene]\ncpu_variant = \"nope\"\n", "scene.cpu_variant"),
    ("[scene]\nextends = \"nope\"\n", "nope"),
    ("[weather]\nrain = 1\n", "weather"),
    ("physics = 3\n", "physics"),
])
def test_bad_scene_names_file_and_key(tmp_path, text, where):
    path = _write(tmp_path, text)
    with pytest.raises(SceneError) as e:
        scene.load(path)
    msg = str(e.value)
    assert where in msg
    assert "\n" not in msg


def test_unknown_scene_lists_the_bundled_ones():
    with pytest.raises(SceneError, match="unknown scene 'nosuch'.*kiosk"):
        scene.load("nosuch")
    with pytest.raises(SceneError, match="not found"):
        scene.load("/no/such/file.toml")


def test_extends_overrides_key_by_key_and_detects_cycles(tmp_path):
    p = _write(tmp_path, '[scene]\nextends = "glass"\nname = "mine"\n[physics]\nstiffness = 49.0\n')
    s = scene.load(p)
    assert s.name == "mine"
    cfg = s.physics()
    assert cfg.stiffness == 49.0
    assert cfg.viscosity == scene.load("glass").physics().viscosity
    _write(tmp_path, '[scene]\nextends = "./b.toml"\n', "a.toml")
    _write(tmp_path, '[scene]\nextends = "./a.toml"\n', "b.toml")
    with pytest.raises(SceneError, match="circular"):
        scene.load(str(tmp_path / "a.toml"))


def test_scene_parsing_starts_neither_taichi_nor_mediapipe():
    # A fresh interpreter: other tests in this process may have started both already.
    code = ("import sys\nfrom app import scene\nfor n in scene.available():\n    scene.load(n)\n"
            "bad = [m for m in ('taichi', 'mediapipe', 'cv2') if m in sys.modules]\n"
            "assert not bad, bad\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=Path(__file__).resolve().parent.parent,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
