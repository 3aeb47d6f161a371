"""SPlisHSPlasH (PyPI pysplishsplash==2.19.0) as a peer, run side by side with our solver.

The peer lives in its own Python environment (it is optional and pins its own numpy): by
default `.venv-peer/` in the repository, or the interpreter named by $WATERDROP_PEER_PYTHON.
Each run is a subprocess executing app/validation/splash_runner.py. Importing the wheel
segfaults on Debian unless the system libGLdispatch is preloaded (its bundled copy clashes with
libGLX), so the subprocess gets LD_PRELOAD; OMP_NUM_THREADS defaults to the core count.

    splash_wcsph_block(particles, steps)  -> {"name", "particles", "ms_per_step", ...} | None
    splash_dfsph_block(particles, sim_s)  -> {"name", "particles", "sim_s_per_wall_s", ...} | None
    splash_dam_break(level)               -> the dam-break comparison for `validate` (dict, with
                                              "reason" instead of "error" when it did not run)
    unavailable_reason()                  -> None when the peer can run, else why not
"""

from __future__ import annotations

import json
import logging
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

log = logging.getLogger("waterdrop.peer")

REPO = Path(__file__).resolve().parents[1]
RUNNER = REPO / "app" / "validation" / "splash_runner.py"
GLDISPATCH = "/lib/x86_64-linux-gnu/libGLdispatch.so.0"
NAME = "SPlisHSPlasH WCSPH"
_found: dict = {}


def _env() -> dict:
    env = dict(os.environ)
    if os.path.exists(GLDISPATCH):
        env["LD_PRELOAD"] = GLDISPATCH
    env.setdefault("OMP_NUM_THREADS", str(os.cpu_count() or 2))
    return env


def _candidates() -> list[str]:
    c = []
    if os.environ.get("WATERDROP_PEER_PYTHON"):
        c.append(os.environ["WATERDROP_PEER_PYTHON"])
    c.append(str(REPO / ".venv-peer" / "bin" / "python"))
    c.append(sys.executable)
    return c


def peer_python() -> tuple[str | None, str]:
    """(interpreter that imports pysplishsplash, "") or (None, reason). Checked once."""
    if "python" in _found:
        return _found["python"], _found["reason"]
    reasons = []
    for py in _candidates():
        if not os.path.exists(py):
            reasons.append(f"{py} does not exist")
            continue
        try:
            p = subprocess.run([py, "-c", "import pysplishsplash"], env=_env(), capture_output=True,
                               text=True, timeout=60)
        except (OSError, subprocess.SubprocessError) as e:
            reasons.append(f"{py}: {e}")
            continue
        if p.returncode == 0:
            _found.update(python=py, reason="")
            return py, ""
        reasons.append(f"{py} cannot import pysplishsplash")
    reason = ("SPlisHSPlasH is not installed (pip install pysplishsplash==2.19.0 into .venv-peer, or set "
              "WATERDROP_PEER_PYTHON): " + "; ".join(reasons))
    _found.update(python=None, reason=reason)
    return None, reason


def unavailable_reason() -> str | None:
    py, why = peer_python()
    return None if py else why


def run_scene(spec: dict, timeout: float = 1800.0) -> dict:
    """Run a runner spec with the peer's Python; raises RuntimeError with a reason on failure."""
    py, why = peer_python()
    if py is None:
        raise RuntimeError(why)
    with tempfile.TemporaryDirectory(prefix="waterdrop-peer-") as tmp:
        sp, out = Path(tmp) / "spec.json", Path(tmp) / "out.json"
        sp.write_text(json.dumps(spec))
        try:
            p = subprocess.run([py, str(RUNNER), str(sp), str(out)], env=_env(), capture_output=True,
                               text=True, timeout=timeout, cwd=tmp)
        except subprocess.TimeoutExpired as e:
            raise RuntimeError(f"SPlisHSPlasH run timed out after {timeout:.0f} s") from e
        if not out.exists():
            tail = " / ".join((p.stderr or p.stdout or "").strip().splitlines()[-3:])
            raise RuntimeError(f"SPlisHSPlasH run failed (exit status {p.returncode}): {tail}")
        return json.loads(out.read_text())


def _box(translation, scale, resolution, thickness=0.0) -> dict:
    return {"geometryFile": "UnitBox.obj", "translation": list(translation), "rotationAxis": [1, 0, 0],
            "rotationAngle": 0, "scale": list(scale), "color": [0.1, 0.4, 0.6, 1.0], "isDynamic": False,
            "isWall": True, "mapInvert": True, "mapThickness": thickness, "mapResolution": list(resolution)}


def _config(radius: float, dt: float, stiffness: float, boundary: int) -> dict:
    # WCSPH with the paper's recipe: linear EOS (exponent 1), poly6 density, spiky gradient,
    # XSPH 0.1, fixed dt (cflMethod 0).
    return {"particleRadius": radius, "numberOfStepsPerRenderUpdate": 4, "gravitation": [0, -9.81, 0],
            "timeStepSize": dt, "cflMethod": 0, "cflFactor": 1, "cflMaxTimeStepSize": 0.005,
            "boundaryHandlingMethod": boundary, "enablePartioExport": False, "enableVTKExport": False,
            "simulationMethod": 0, "kernel": 2, "gradKernel": 3,
            "WCSPH": {"stiffness": stiffness, "exponent": 1}}


def _material() -> dict:
    return {"id": "Fluid", "density0": 1000, "viscosityMethod": 1, "Standard viscosity": {"viscosity": 0.01},
            "XSPH": {"xsph": 0.1, "xsphBoundary": 0.0}}


SPACING_BLOCK = 0.05
BLOCK_START = [-1.95, 0.05, -0.5]  # the block's corner in the 4 x 3 x 1.5 m box centred at (0, 1.5, 0)


def block_dims(particles: int) -> tuple[int, int]:
    """(nx = nz, ny) particles of the dam-break block, 20 x 25 x 20 for 10k, resized to about
    `particles`; our bench builds the same block (app/bench.py)."""
    nx = max(2, round((particles / 1.25) ** (1 / 3)))
    return nx, max(2, round(particles / (nx * nx)))


def block_scene(particles: int, spacing: float = 0.05, dt: float = 0.0005) -> dict:
    """The 10k dam-break block of reference/peers.md (20 x 25 x 20 in a 4 x 3 x 1.5 m box, volume
    map walls, k = 2e5), its block resized to about `particles`."""
    nx, ny = block_dims(particles)
    start = BLOCK_START
    end = [start[0] + (nx + 1) * spacing, start[1] + (ny + 1) * spacing, start[2] + (nx + 1) * spacing]
    return {"Configuration": _config(spacing / 2, dt, 200000.0, 2), "Materials": [_material()],
            "RigidBodies": [_box([0, 1.5, 0], [4, 3, 1.5], [40, 30, 15])],
            "FluidBlocks": [{"denseMode": 0, "start": start, "end": end}]}


def splash_wcsph_block(particles: int, steps: int) -> dict | None:
    """ms per step of SPlisHSPlasH WCSPH on the dam-break block (fixed dt 0.5 ms, all cores),
    initialisation excluded; None (reason logged) when the peer is not installed or fails."""
    dt = 0.0005
    spec = {"scene": block_scene(particles, dt=dt), "stop_at": (steps + 2) * dt, "front": None,
            "max_steps": steps}
    try:
        r = run_scene(spec)
    except RuntimeError as e:
        log.info("peer skipped: %s", e)
        return None
    return {"name": NAME, "particles": r["particles"], "ms_per_step": r["ms_per_step"], "steps": r["steps"],
            "median_ms_per_step": r["median_ms_per_step"], "dt": dt, "threads": r["omp_threads"]}


def _dfsph_config(radius: float) -> dict:
    # the stock DamBreakModel settings (reference/peers.md): CFL time step up to 5 ms, mean
    # density error 0.05 %, divergence error 0.1 %, the divergence solve on
    return {"particleRadius": radius, "numberOfStepsPerRenderUpdate": 4, "gravitation": [0, -9.81, 0],
            "timeStepSize": 0.001, "cflMethod": 1, "cflFactor": 1, "cflMaxTimeStepSize": 0.005,
            "boundaryHandlingMethod": 2, "enablePartioExport": False, "enableVTKExport": False,
            "simulationMethod": 4,
            "DFSPH": {"minIterations": 2, "maxIterations": 100, "maxError": 0.05, "maxIterationsV": 100,
                      "maxErrorV": 0.1, "enableDivergenceSolver": True}}


def splash_dfsph_block(particles: int, sim_seconds: float) -> dict | None:
    """Simulated seconds per wall second of SPlisHSPlasH's DFSPH on the dam-break block from its
    start (initialisation excluded); None (reason logged) when the peer is not installed or fails."""
    scene = block_scene(particles)
    scene["Configuration"] = _dfsph_config(SPACING_BLOCK / 2)
    scene["Materials"] = [{"id": "Fluid", "density0": 1000, "viscosityMethod": 1,
                           "Standard viscosity": {"viscosity": 0.01}}]
    try:
        r = run_scene({"scene": scene, "stop_at": sim_seconds, "front": None})
    except RuntimeError as e:
        log.info("peer skipped: %s", e)
        return None
    wall = r["step_wall_s"]
    return {"name": "SPlisHSPlasH DFSPH", "particles": r["particles"], "sim_seconds": sim_seconds,
            "wall_s": round(wall, 3), "sim_s_per_wall_s": round(sim_seconds / wall, 4) if wall else None,
            "steps": r["steps"], "dt_mean": r["dt_mean"], "threads": r["omp_threads"],
            "loadavg": r.get("loadavg")}


def dam_break_scene(level: int) -> tuple[dict, float]:
    """Martin & Moyce column of validation.dam_break at `level`, as many particles as ours, with
    particle walls (Akinci 2012), k = 1e6 (c = 31.6 m/s, as our K = 1000), and the peer runs' dt
    of 0.25 ms at r = 0.0125 m scaled with the particle size.

    SPlisHSPlasH puts a block's particles at start + (i + 1) * diameter, and particle walls need
    that one-diameter clearance (half a spacing, as ours, blew up: rho_max 3 rho0 in the first
    steps). So the block starts at the walls and the tank is one spacing deeper than ours, to hold
    the same number of layers across; along x and y the column is ours shifted by half a spacing.
    """
    from app.validation import dam_break as db

    s = db.A / level
    counts = [lattice_count(db.A, s), lattice_count(db.N2 * db.A, s), lattice_count(db.DEPTH, s)]
    depth = (counts[2] + 1) * s
    start = [0.0, 0.0, -depth / 2]
    end = [start[k] + (counts[k] + 1) * s for k in range(3)]
    dt = 0.00025 * (s / 2) / 0.0125
    scene = {"Configuration": _config(s / 2, dt, db.STIFFNESS * 1000.0, 0), "Materials": [_material()],
             "RigidBodies": [_box([db.LENGTH / 2, db.TANK_H / 2, 0], [db.LENGTH, db.TANK_H, depth],
                                  [60, 36, 10])],
             "FluidBlocks": [{"denseMode": 0, "start": start, "end": end}]}
    return scene, dt


def lattice_count(length: float, spacing: float) -> int:
    """Particles sim.seeding puts along `length` (half a spacing inside each end)."""
    return int(math.floor((length - spacing) / spacing + 1e-9)) + 1


def splash_dam_break(level: int, particles_expected: int | None = None) -> dict:
    """Run the peer on our dam break at `level`; errors against Martin & Moyce like ours."""
    from app.validation import dam_break as db

    out = {"name": NAME, "level": level}
    why = unavailable_reason()
    if why:
        out["reason"] = why
        return out
    scene, dt = dam_break_scene(level)
    s = db.A / level
    t_end = db.T_END * db.time_scale()
    spec = {"scene": scene, "stop_at": t_end, "sample_every": db.FRAME,
            "front": {"a": db.A, "x0": 0.0, "band": 1.5 * s}}
    try:
        r = run_scene(spec)
    except RuntimeError as e:
        out["reason"] = str(e)
        return out
    ts = db.time_scale()
    T = [q["t"] / ts for q in r["samples"]]
    Z = [q["Z"] for q in r["samples"]]
    out.update(particles=r["particles"], steps=r["steps"], wall_s=round(r["step_wall_s"], 3),
               ms_per_step=r["ms_per_step"], dt=dt, threads=r["omp_threads"],
               initial_extent=r["initial_extent"],
               rho_max_early=max((q["rho_max"] for q in r["samples"][:5]), default=None))
    if particles_expected and r["particles"] != particles_expected:
        out["note"] = f"particle count {r['particles']} differs from ours ({particles_expected})"
    try:
        e = db.mm_errors(T, Z)
    except ValueError as exc:
        out.update(error=None, reason=str(exc))
        return out
    out.update(error=e["rms_shifted"], error_name="rms_front_Z_shifted", **e,
               series={"T": [round(x, 4) for x in T[:: max(1, math.ceil(len(T) / 200))]],
                       "Z": [round(x, 4) for x in Z[:: max(1, math.ceil(len(Z) / 200))]]})
    return out
