"""The drop's static l = 2 stiffness (scripts/csf_stiffness.py): the surface force and the frozen
Laplace pressure together restore the mode at about Rayleigh's frequency."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "csf_stiffness.py"


def _script():
    spec = importlib.util.spec_from_file_location("csf_stiffness", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_static_stiffness_of_the_l2_mode_gives_rayleighs_frequency():
    # measured 1.105 at R = 6 (1.08 at 8). The settled Laplace pressure carries most of it (the
    # surface force alone, pressure 0, gives K_ee about -4e-5 at R = 8), so it fails when the
    # settled pressure or the force's strength goes wrong
    r = _script().stiffness(6, 0.005, pressure=True)
    assert 0.95 < r["omega_over_rayleigh"] < 1.2
