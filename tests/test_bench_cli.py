"""`waterdrop bench --json` runs headless and keeps the schema of DESIGN.md (tiny sizes)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_bench_json_schema():
    out = subprocess.run(
        [sys.executable, "-m", "app", "bench", "--json", "--particles", "300,1200", "--steps", "4",
         "--no-render", "--no-peer", "--throughput-particles", "300", "--sim-seconds", "0.05"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)  # stdout holds the JSON object only
    assert data["backend"] in ("cpu", "cuda", "vulkan") and data["device"]
    rows = [r for r in data["sim"] if r["scene"] == "dam_break_block"]
    assert [r["particles"] for r in rows] == sorted(r["particles"] for r in rows)
    assert all(r["ms_per_step"] > 0 and r["steps"] >= 4 for r in data["sim"])
    assert {r["scene"] for r in data["sim"]} >= {"glass_surface_tension_on", "glass_surface_tension_off"}
    assert data["peer"] is None and data["render"] == [] and data["peer_dfsph"] is None
    rows = data["throughput"]  # simulated seconds per wall second, both schemes, both scenes
    assert {(r["scene"], r["solver"]) for r in rows} == {
        (s, v) for s in ("dam_break_block", "glass_dragged") for v in ("wcsph", "dfsph")}
    assert all(r["sim_s_per_wall_s"] > 0 and r["sim_seconds"] > 0 and r["substeps"] >= 1 for r in rows)
    assert all(r["iterations_per_substep"] >= 0 for r in rows if r["solver"] == "dfsph")


def test_bench_rejects_bad_counts():
    out = subprocess.run([sys.executable, "-m", "app", "bench", "--particles", "ten"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "--particles" in out.stderr
    out = subprocess.run([sys.executable, "-m", "app", "bench", "--throughput-particles", "5k"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "--throughput-particles" in out.stderr


def test_bench_rejects_an_unknown_solver():
    out = subprocess.run([sys.executable, "-m", "app", "bench", "--solvers", "dfsph,sph"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "--solvers" in out.stderr and "'dfsph,sph'" in out.stderr
