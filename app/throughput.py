"""Simulated seconds per wall second for `waterdrop bench`: both time-step schemes (WCSPH, DFSPH)
on the dam-break block and on the kiosk's glass dragged by the hand, and SPlisHSPlasH's DFSPH on
the same block in the same run (app/peer.py).

Each run builds its scene, advances one frame (compilation) and resets, then times
`sim_seconds` of simulated time from the start in frames of 1/30 s; the glass moves on a
sinusoid of 5 cm at 1 Hz (up to 0.31 m/s, about a hand shaking a glass gently).
"""

from __future__ import annotations

import logging
import math
import time

log = logging.getLogger("waterdrop.bench")

FRAME = 1 / 30
DRAG_AMPLITUDE = 0.05  # m
DRAG_FREQUENCY = 1.0  # Hz


def glass_drag_scene(particles: int, solver: str) -> dict:
    """The kiosk's water body (a glass 0.16 m wide filled 0.1 m), its spacing set for `particles`."""
    from app.bench import glass_scene

    scene = glass_scene(0.0)
    volume = math.pi * 0.08**2 * 0.1
    scene["fluid"]["spacing"] = round((volume / particles) ** (1 / 3), 5)
    scene["physics"]["solver"] = solver
    return scene


def run_for(scene: dict, sim_seconds: float, drag: bool) -> dict:
    import sim

    fluid = sim.build(scene)
    _advance(fluid, 0, drag)  # compile every kernel of the run
    fluid.reset()
    frames = max(1, round(sim_seconds / FRAME))
    substeps, dens, div, peak = 0, 0, 0, 0.0
    t0 = time.perf_counter()
    for k in range(frames):
        _advance(fluid, k, drag)
        st = fluid.stats()
        substeps += st["substeps"]
        dens += st.get("density_iterations", 0)
        div += st.get("divergence_iterations", 0)
        peak = max(peak, st["density_error_max"])
    wall = time.perf_counter() - t0
    out = {"particles": fluid.n, "solver": scene["physics"].get("solver", "wcsph"),
           "sim_seconds": round(frames * FRAME, 4), "wall_s": round(wall, 3),
           "sim_s_per_wall_s": round(frames * FRAME / wall, 4), "substeps": substeps,
           "ms_per_substep": round(1000 * wall / max(1, substeps), 3),
           "dt_mean_ms": round(1000 * frames * FRAME / max(1, substeps), 3),
           "density_error_max": round(peak, 4)}
    if out["solver"] == "dfsph":
        per = max(1, substeps)
        out["iterations_per_substep"] = round((dens + div) / per, 2)
        out["density_iterations_per_substep"] = round(dens / per, 2)
        out["divergence_iterations_per_substep"] = round(div / per, 2)
    return out


def _advance(fluid, k: int, drag: bool) -> None:
    import sim

    if not drag:
        fluid.advance(FRAME)
        return
    t = (k + 1) * FRAME
    x = DRAG_AMPLITUDE * math.sin(2 * math.pi * DRAG_FREQUENCY * t)
    fluid.advance(FRAME, sim.Control(container_position=(x, 0.0, 0.0)))


def rows(counts, sim_seconds: float, solvers=("wcsph", "dfsph")) -> list[dict]:
    from app.bench import block_scene

    out = []
    for n in counts:
        for solver in solvers:
            for name, scene, drag in (("dam_break_block", block_scene(n, solver=solver), False),
                                      ("glass_dragged", glass_drag_scene(n, solver), True)):
                row = {"scene": name, **run_for(scene, sim_seconds, drag)}
                out.append(row)
                log.info("%s %s %d: %.3f simulated s per wall s", name, solver, row["particles"],
                         row["sim_s_per_wall_s"])
    return out


def peer_row(rows_: list[dict], sim_seconds: float) -> dict | None:
    """SPlisHSPlasH's DFSPH on the 10k block (or the nearest count run), with our DFSPH's ratio."""
    from app.peer import splash_dfsph_block

    ours = [r for r in rows_ if r["scene"] == "dam_break_block" and r["solver"] == "dfsph"]
    if not ours:
        return None
    mine = min(ours, key=lambda r: abs(r["particles"] - 10000))
    theirs = splash_dfsph_block(mine["particles"], sim_seconds)
    if theirs:
        theirs["ratio_ours_over_peer"] = round(mine["sim_s_per_wall_s"] / theirs["sim_s_per_wall_s"], 3)
        theirs["ours"] = {k: mine[k] for k in ("particles", "sim_s_per_wall_s", "wall_s")}
    return theirs
