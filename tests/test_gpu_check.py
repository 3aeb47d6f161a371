"""scripts/gpu-check.sh on the CPU (--cpu skips CUDA): every step runs and the one JSON holds each
step's result, so the script is known to work before a GPU machine is lent for a few minutes."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "gpu-check.sh"

pytestmark = pytest.mark.skipif(shutil.which("bash") is None or shutil.which("timeout") is None,
                                reason="bash and coreutils' timeout are needed")


def test_gpu_check_on_the_cpu_writes_one_json_with_every_step(tmp_path):
    out = tmp_path / "check.json"
    r = subprocess.run(["bash", str(SCRIPT), "--cpu", "--out", str(out)], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    doc = json.loads(out.read_text())
    assert doc["format"] == "waterdrop-gpu-check" and doc["mode"] == "cpu" and doc["ok"]
    steps = doc["steps"]
    assert set(steps) == {"setup", "bench", "kiosk", "render"}
    assert all(s["rc"] == 0 and s["seconds"] >= 0 for s in steps.values())
    assert steps["bench"]["result"]["backend"] == "cpu" and steps["bench"]["result"]["sim"]
    k = doc["kiosk"]
    assert k["backend"] == "cpu" and k["frames"] == 20 and k["fps"] > 0
    assert k["slow_motion_mean"] is not None and 0 < k["slow_motion_mean"] <= 1  # measured, not fixed
    assert steps["render"]["result"]["frames"] == 2
    assert doc["total_s"] < 600
    # An existing report is never replaced.
    r = subprocess.run(["bash", str(SCRIPT), "--cpu", "--out", str(out)], cwd=ROOT, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "exists" in r.stderr
