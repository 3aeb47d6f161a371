"""Scene physics parsing (pure Python: no Taichi is started)."""

import pytest

from sim.config import PhysicsConfig
from sim.errors import ConfigError


def test_defaults_and_values():
    cfg = PhysicsConfig.from_scene({
        "physics": {"stiffness": 50, "dt": "auto", "pressure": "general"},
        "fluid": {"spacing": 0.01, "box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}},
        "container": {"type": "glass", "radius": 0.05},
    })
    assert cfg.dt is None and cfg.pressure == "general" and cfg.h == pytest.approx(0.02)
    assert cfg.shapes[0].kind == "box" and cfg.container.kind == "glass"


@pytest.mark.parametrize("scene, key", [
    ({"physics": {"stiffnes": 1}}, "physics.stiffnes"),
    ({"physics": {"stiffness": -1}}, "physics.stiffness"),
    ({"physics": {"dt": "soon"}}, "physics.dt"),
    ({"physics": {"pressure": "exact"}}, "physics.pressure"),
    ({"physics": {"gravity": [0, 1]}}, "physics.gravity"),
    ({"fluid": {"box": [{"min": [0, 0, 0], "max": [0, 1, 1]}]}}, "fluid.box[0]"),
    ({"container": {"type": "bucket"}}, "container.type"),
    ({"world": {"min": [0, 0, 0], "max": [1, -1, 1]}}, "world.min"),
    ({"physics": []}, "physics"),
])
def test_errors_name_the_key(scene, key):
    with pytest.raises(ConfigError) as e:
        PhysicsConfig.from_scene(scene)
    assert str(e.value).startswith(key)
