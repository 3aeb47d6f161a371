"""Performance measurements for `waterdrop bench`: simulated seconds per wall second for both
time-step schemes against SPlisHSPlasH's DFSPH (app/throughput.py), ms per SPH step against
particle count, the saving of compiled-out surface tension, the renderer, and SPlisHSPlasH's
WCSPH side by side.

The dam-break block matches the peer's (reference/peers.md): 20 x 25 x 20 particles at 0.05 m
spacing in a 4 x 3 x 1.5 m box for 10k, resized for other counts.
"""

from __future__ import annotations

import logging
import math
import time

log = logging.getLogger("waterdrop.bench")

SPACING = 0.05


def block_scene(particles: int, **physics) -> dict:
    from app.peer import BLOCK_START, block_dims

    nx, ny = block_dims(particles)
    start = BLOCK_START
    end = [start[0] + nx * SPACING, start[1] + ny * SPACING, start[2] + nx * SPACING]
    p = {"stiffness": 2450.0, "xsph": 0.1, "dt": "auto", "max_substeps": 100000}  # c = 49.5 m/s
    p.update(physics)
    return {
        "physics": p,
        "fluid": {"spacing": SPACING, "box": [{"min": start, "max": end}]},
        "container": {"type": "box", "position": [0, 1.5, 0], "size": [4, 3, 1.5]},
        "world": {"min": [-2.05, -0.05, -0.8], "max": [2.05, 3.05, 0.8]},
    }


def glass_scene(surface_tension: float) -> dict:
    """The kiosk's water body: a glass 0.16 m wide filled 0.1 m at 0.006 m spacing (~10k)."""
    return {
        "physics": {"stiffness": 100.0, "viscosity": 0.5, "xsph": 0.1, "surface_tension": surface_tension,
                    "max_substeps": 100000},
        "fluid": {"spacing": 0.006, "cylinder": [{"center": [0, 0, 0], "radius": 0.08, "height": 0.1}]},
        "container": {"type": "glass", "radius": 0.08, "height": 0.2},
        "world": {"min": [-0.3, 0, -0.2], "max": [0.3, 0.4, 0.2]},
    }


def time_steps(scene: dict, steps: int, warmup: int = 5) -> dict:
    """Build, run `warmup` substeps (compilation), then time `steps` substeps."""
    import sim

    fluid = sim.build(scene)
    t0 = time.perf_counter()
    _run_substeps(fluid, warmup)
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    done = _run_substeps(fluid, steps)  # one launch a substep: the headline number
    wall = time.perf_counter() - t0
    fluid.profile = True  # then one kernel a pass, for the phase breakdown
    _run_substeps(fluid, 2)
    fluid.timers = dict.fromkeys(fluid.timers, 0.0)
    t0 = time.perf_counter()
    profiled = _run_substeps(fluid, max(2, steps // 2))
    wall_profiled = time.perf_counter() - t0
    return {"particles": fluid.n, "ms_per_step": round(1000 * wall / done, 3), "steps": done,
            "first_steps_s": round(compile_s, 2),
            "ms_per_step_per_pass_kernels": round(1000 * wall_profiled / profiled, 3),
            "phases_ms": {k: round(1000 * v / profiled, 3) for k, v in fluid.timers.items()}}


def _run_substeps(fluid, count: int) -> int:
    done = 0
    while done < count:
        before = fluid.steps
        limit, _ = fluid.dt_limit()
        fluid.advance(limit)  # one substep
        done += fluid.steps - before
    return done


def run(particle_counts=(1000, 5000, 10000, 20000), steps: int = 100, render: bool = True,
        peer: bool = True, progress=None, throughput_counts=(5000, 10000, 20000),
        sim_seconds: float = 0.5, solvers=("wcsph", "dfsph")) -> dict:
    from app import throughput
    from sim import backend

    name = backend.init()
    out: dict = {"backend": name, "device": backend.device(), "sim": [], "render": [], "peer": None,
                 "throughput": [], "peer_dfsph": None}
    out["throughput"] = throughput.rows(throughput_counts, sim_seconds, solvers)
    if peer and out["throughput"]:
        out["peer_dfsph"] = throughput.peer_row(out["throughput"], sim_seconds)
    for n in particle_counts:
        row = time_steps(block_scene(n), steps)
        row["scene"] = "dam_break_block"
        out["sim"].append(row)
        log.info("sim %d particles: %.2f ms/step", row["particles"], row["ms_per_step"])
    for sigma in (0.0728, 0.0):
        row = time_steps(glass_scene(sigma), max(20, steps // 2))
        row["scene"] = "glass_surface_tension_" + ("on" if sigma else "off")
        out["sim"].append(row)
        log.info("%s: %.2f ms/step", row["scene"], row["ms_per_step"])
    if render:
        from render.bench import bench_rows

        sizes = [(640, 360), (1280, 720)] + ([(1920, 1080)] if backend.is_gpu() else [])
        out["render"] = bench_rows(sizes=sizes, particles=10000)
    if peer:
        from app.peer import splash_wcsph_block

        ours = next((r for r in out["sim"] if r["scene"] == "dam_break_block"
                     and math.isclose(r["particles"], 10000, rel_tol=0.1)), None)
        theirs = splash_wcsph_block(ours["particles"] if ours else 10000, steps)
        if theirs and ours:
            theirs["ratio"] = round(ours["ms_per_step"] / theirs["ms_per_step"], 3)
        out["peer"] = theirs
    return out
