"""Scene parsing for the renderer: pure Python, errors name the key."""

import subprocess
import sys

import pytest

from render.config import RenderConfig, RenderConfigError


def test_defaults_and_values():
    rc = RenderConfig.from_scene({"render": {"width": 320, "height": 180, "absorption": [4.0, 1.2, 0.6],
                                             "refraction": "single", "container": False},
                                  "camera": {"position": [0, 0.3, 0.5], "target": [0, 0.1, 0], "fov": 45}})
    assert (rc.width, rc.height) == (320, 180)
    assert rc.absorbs and rc.refraction == "single" and rc.container is False
    assert rc.camera.fov == 45.0 and rc.camera.position == (0.0, 0.3, 0.5)
    d = RenderConfig.from_scene({})
    assert (d.width, d.height, d.refraction, d.absorbs) == (640, 360, "two_surface", False)
    assert d.environment.kind == "studio" and d.environment.has_table and d.camera.follow == "none"
    st = RenderConfig.from_scene({"environment": {"kind": "studio", "table_height": 0.02, "tile": 0.05,
                                                  "shadow": 0.3}, "camera": {"follow": "water"}})
    assert (st.environment.table_height, st.environment.tile, st.environment.shadow) == (0.02, 0.05, 0.3)
    assert st.camera.follow == "water"
    assert not RenderConfig.from_scene({"environment": {"kind": "procedural"}}).environment.has_table


@pytest.mark.parametrize("scene, key", [
    ({"render": {"width": "big"}}, "render.width"),
    ({"render": {"width": 8}}, "render.width"),
    ({"render": {"height": 1.5}}, "render.height"),
    ({"render": {"iso": 1.2}}, "render.iso"),
    ({"render": {"step": 0}}, "render.step"),
    ({"render": {"absorption": [1, 2]}}, "render.absorption"),
    ({"render": {"absorption": [1, -2, 0]}}, "render.absorption"),
    ({"render": {"refraction": "three"}}, "render.refraction"),
    ({"render": {"container": "yes"}}, "render.container"),
    ({"render": {"widht": 320}}, "render.widht"),
    ({"render": 5}, "render"),
    ({"camera": {"fov": 0}}, "camera.fov"),
    ({"camera": {"position": [0, 0, 0], "target": [0, 0, 0]}}, "camera.target"),
    ({"camera": {"position": [0, 1, 0], "target": [0, 0, 0]}}, "camera.target"),
    ({"camera": {"position": [0, float("nan"), 0]}}, "camera.position"),
    ({"environment": {"kind": "hdr"}}, "environment.kind"),
    ({"environment": {"kind": "cubemap", "files": ["a.png"]}}, "environment.files"),
    ({"environment": {"kind": "cubemap", "files": [f"missing{i}.png" for i in range(6)]}},
     "environment.files[0]"),
    ({"environment": {"kind": "equirect"}}, "environment.file"),
    ({"environment": {"kind": "equirect", "file": "nowhere.jpg"}}, "environment.file"),
    ({"environment": {"sun_direction": [0, 0, 0]}}, "environment.sun_direction"),
    ({"environment": {"tile": 0}}, "environment.tile"),
    ({"environment": {"shadow": 1.5}}, "environment.shadow"),
    ({"environment": {"kind": "procedural", "tile": 0.05}}, "environment.kind"),
    ({"camera": {"follow": "hand"}}, "camera.follow"),
])
def test_errors_name_the_key(scene, key):
    with pytest.raises(RenderConfigError) as e:
        RenderConfig.from_scene(scene)
    assert str(e.value).startswith(key + ":"), str(e.value)
    assert isinstance(e.value, ValueError)


def test_relative_files_resolve_against_base_dir(tmp_path):
    (tmp_path / "sky.png").write_bytes(b"")
    scene = {"environment": {"kind": "equirect", "file": "sky.png"}}
    rc = RenderConfig.from_scene(scene, base_dir=str(tmp_path))
    assert rc.environment.files == (str(tmp_path / "sky.png"),)


def test_parsing_does_not_import_taichi():
    code = ("import sys; from render import RenderConfig; "
            "RenderConfig.from_scene({'render': {'width': 64}}); import render.hud, render.camera; "
            "print('taichi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
