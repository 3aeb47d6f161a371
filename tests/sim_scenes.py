"""Small physics scenes shared by the simulation tests."""

import copy


def column(height: float = 0.24, spacing: float = 0.02, form: str = "accurate", **physics) -> dict:
    """A water column at rest in a closed box 0.16 m wide."""
    p = {"stiffness": 400.0, "viscosity": 5.0, "xsph": 0.1, "pressure": form}
    p.update(physics)
    return {
        "physics": p,
        "fluid": {"spacing": spacing, "box": [{"min": [-0.08, 0, -0.08], "max": [0.08, height, 0.08]}]},
        "container": {"type": "box", "position": [0, 0.25, 0], "size": [0.16, 0.5, 0.16]},
        "world": {"min": [-0.2, 0, -0.2], "max": [0.2, 0.6, 0.2]},
    }


def free_drop(form: str = "accurate", spin: float = 0.0, **physics) -> dict:
    """A cube of fluid flying and spinning in zero gravity, far from any wall."""
    p = {"stiffness": 100.0, "gravity": [0, 0, 0], "pressure": form, "clamp_negative_pressure": False}
    p.update(physics)
    return {
        "physics": p,
        "fluid": {"spacing": 0.01, "box": [{"min": [-0.04, -0.04, -0.04], "max": [0.04, 0.04, 0.04]}],
                  "velocity": [0.3, 0.1, 0.0], "angular_velocity": [0.0, spin, 2.0 * spin], "jitter": 0.2},
        "container": {"type": "none"},
        "world": {"min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
    }


def glass(fill: float = 0.06, **physics) -> dict:
    p = {"stiffness": 100.0, "viscosity": 2.0, "xsph": 0.1}
    p.update(physics)
    return {
        "physics": p,
        "fluid": {"spacing": 0.01, "cylinder": [{"center": [0, 0, 0], "radius": 0.04, "height": fill}]},
        "container": {"type": "glass", "position": [0, 0, 0], "radius": 0.04, "height": 0.12},
        "world": {"min": [-0.3, 0, -0.2], "max": [0.3, 0.3, 0.2]},
    }


def with_(scene: dict, **sections) -> dict:
    out = copy.deepcopy(scene)
    for name, values in sections.items():
        out.setdefault(name, {}).update(values)
    return out
