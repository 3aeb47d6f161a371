"""The GPU code path without a GPU: a small scene on Taichi's Vulkan backend (Mesa's lavapipe on
a plain CPU) against the same scene on the CPU backend, so the branches that only run on a GPU
(parallel scatter, blocked prefix sum, the renderer's GPU path) run on every submission.

Each backend runs in a process of its own (tests/backend_run.py): Taichi is initialised once
per process. About 270 particles, 12 frames with the glass dragged, a 96x54 picture.

Tolerances: the two backends sum in different orders (atomics, parallel scans) in float32, so
positions may differ by rounding that the solver then carries; 12 frames keep that far below a
particle spacing (measured on lavapipe: 3e-6 m against a 0.014 m spacing). Limits: positions
within 1 % of the spacing, densities within 0.1 % of the rest density, the picture >= 30 dB PSNR.

Where Vulkan cannot start: CI (.ci/run) installs mesa-vulkan-drivers and sets
WATERDROP_REQUIRE_VULKAN=1 when that worked; then a Vulkan that does not initialise fails here
with its reason. Elsewhere (a laptop without the driver) the tests skip, saying why.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
RUNNER = ROOT / "tests" / "backend_run.py"
ICD_DIRS = [Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d")]

# WCSPH: DFSPH stops its iterations on an error threshold, so the last bit of a float sum can
# change an iteration count and the two runs part after a frame (same statistics, other particles)
SCENE = """
[scene]
extends = "kiosk-cpu"
name = "backend-compare"
[physics]
solver = "wcsph"
stiffness = 25.0
cfl = 0.6
[fluid]
spacing = 0.014
[[fluid.cylinder]]
center = [0.0, 0.007, 0.0]
radius = 0.06
height = 0.1
"""


def _required() -> bool:
    return os.environ.get("WATERDROP_REQUIRE_VULKAN") == "1"


def _unavailable(why: str):
    if _required():
        pytest.fail(f"Vulkan is required here (WATERDROP_REQUIRE_VULKAN=1) but {why}")
    pytest.skip(f"{why}; install mesa-vulkan-drivers to run the Vulkan path on a CPU")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, dict]:
    if not any(d.is_dir() and any(d.glob("*.json")) for d in ICD_DIRS):
        _unavailable("no Vulkan driver is installed (no ICD file in /usr/share/vulkan/icd.d)")
    d = tmp_path_factory.mktemp("backends")
    scene = d / "small.toml"
    scene.write_text(SCENE)
    procs = {}
    for name in ("cpu", "vulkan"):  # both at once: two processes, two cores
        env = dict(os.environ, WATERDROP_BACKEND=name, PYTHONPATH=str(ROOT))
        procs[name] = subprocess.Popen([sys.executable, str(RUNNER), str(scene), str(d / f"{name}.npz")],
                                       cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                       text=True)
    out = {}
    for name, p in procs.items():
        _, err = p.communicate(timeout=400)
        if p.returncode != 0:
            last = (err.strip().splitlines() or ["(no message)"])[-1]
            if name == "vulkan":
                _unavailable(f"the Vulkan run failed: {last}")
            pytest.fail(f"the CPU run failed: {err[-3000:]}")
        out[name] = dict(np.load(d / f"{name}.npz"))
    assert str(out["vulkan"]["backend"]) == "vulkan" and str(out["cpu"]["backend"]) == "cpu"
    return out


def test_vulkan_simulation_agrees_with_the_cpu(runs):
    a, b = runs["cpu"], runs["vulkan"]
    assert 150 <= a["positions"].shape[0] <= 600
    assert a["positions"].shape == b["positions"].shape
    assert int(a["substeps"]) == int(b["substeps"])  # the same adaptive steps were taken
    spacing = 0.014
    dx = float(np.abs(a["positions"] - b["positions"]).max())
    assert dx <= 0.01 * spacing, f"positions differ by up to {dx:.2e} m"
    rho = float(np.abs(a["densities"] - b["densities"]).max())
    assert rho <= 1e-3 * 1000.0, f"densities differ by up to {rho:.3f} kg/m^3"
    moved = float(np.abs(a["positions"] - a["positions"].mean(0)).max())
    assert moved > 0.01  # the comparison is of water that exists, not of empty arrays


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(255.0**2 / mse)


def test_vulkan_picture_agrees_with_the_cpu(runs):
    a, b = runs["cpu"]["image"], runs["vulkan"]["image"]
    assert a.shape == b.shape == (54, 96, 3)
    assert float(a.std()) > 10.0  # a picture, not a blank
    assert psnr(a, b) >= 30.0, f"PSNR {psnr(a, b):.1f} dB"
