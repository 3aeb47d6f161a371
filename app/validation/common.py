"""Shared pieces of the validation cases: running a scene, sampling it, and shape measures."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

G = 9.81

# physics keys every scene of this process gets on top of its own (a job sets them, e.g.
# {"surface_tension_model": "paper"} for the surface-tension cases' extra variant)
PHYSICS_OVERRIDES: dict = {}


def with_overrides(scene: dict) -> dict:
    if not PHYSICS_OVERRIDES:
        return scene
    out = dict(scene)
    out["physics"] = {**scene.get("physics", {}), **PHYSICS_OVERRIDES}
    return out


@dataclass
class SimRun:
    """What one simulation run of a case produced."""

    particles: int
    samples: list[dict] = field(default_factory=list)
    wall_s: float = 0.0  # time spent in fluid.advance (build and sampling excluded)
    build_s: float = 0.0
    steps: int = 0
    dt_min: float = math.inf
    dt_max: float = 0.0
    dt_limits: set[str] = field(default_factory=set)
    density_error_max: float = 0.0
    max_speed: float = 0.0
    failed: str | None = None  # the SimError message when the run stopped early
    work_j: dict = field(default_factory=dict)  # each force term's work (physics.energy_budget)


def run_scene(scene: dict, t_end: float, frame: float, probe: Callable[[object], dict],
              sample_every: int = 1, setup: Callable[[object], None] | None = None,
              control: Callable[[float], object] | None = None) -> SimRun:
    """Build the scene, advance it to t_end in frames, call probe(state) every sample_every frames.

    setup(fluid) runs once after the build (e.g. to set an initial velocity field). A SimError
    ends the run early and is recorded in `failed`; samples up to then are kept.
    """
    import sim

    t0 = time.perf_counter()
    fluid = sim.build(with_overrides(scene))
    if setup is not None:
        setup(fluid)
    run = SimRun(particles=fluid.n, build_s=time.perf_counter() - t0)
    run.samples.append(probe(fluid.state()))
    frames = max(1, round(t_end / frame))
    try:
        for k in range(1, frames + 1):
            ctl = control(k * frame) if control is not None else None
            t1 = time.perf_counter()
            fluid.advance(frame, ctl)
            run.wall_s += time.perf_counter() - t1
            st = fluid.stats()
            if st["substeps"]:
                run.dt_min = min(run.dt_min, st["dt"])
                run.dt_max = max(run.dt_max, st["dt"])
                run.dt_limits.add(st["dt_limit"])
            run.density_error_max = max(run.density_error_max, st["density_error_max"])
            run.max_speed = max(run.max_speed, st["max_speed"])
            if k % sample_every == 0 or k == frames:
                run.samples.append(probe(fluid.state()))
    except sim.SimError as e:
        run.failed = str(e)
    run.steps = fluid.stats()["steps"]
    run.work_j = fluid.work()
    return run


def row(case: str, variant: str, run: SimRun, error: float | None, error_name: str,
        reason: str | None = None, **extra) -> dict:
    """One result row: the JSON contract's keys first, then details.

    A row without an error (the simulation stopped, or the analysis refused the run: `reason`)
    has status "failed" and says why in "reason"; it is never given a number.
    """
    value = None if error is None or not math.isfinite(error) else float(error)
    why = run.failed or reason or (None if value is not None else "no error value")
    r = {
        "case": case,
        "variant": variant,
        "particles": run.particles,
        "error": value if why is None else None,
        "error_name": error_name,
        "status": "ok" if why is None else "failed",
        "wall_s": round(run.wall_s, 3),
        "build_s": round(run.build_s, 3),
        "steps": run.steps,
        "dt_min": run.dt_min if math.isfinite(run.dt_min) else None,
        "dt_max": run.dt_max or None,
        "dt_limits": sorted(run.dt_limits),
        "density_error_max": run.density_error_max,
        "max_speed": run.max_speed,
    }
    if why:
        r["reason"] = why
    if run.failed:
        r["failed"] = run.failed
    r.update(extra)
    return r


def centroid(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, np.float64).mean(axis=0)


def second_moments(x: np.ndarray) -> np.ndarray:
    """Covariance (3x3) of the particle positions about their centroid (equal masses)."""
    d = np.asarray(x, np.float64) - centroid(x)
    return d.T @ d / max(1, len(d))


def axis_ratio_y(x: np.ndarray) -> float:
    """sqrt(<dy^2> / mean(<dx^2>, <dz^2>)): > 1 prolate along y, < 1 oblate, 1 for a sphere.

    Signed (unlike an eigenvalue ratio), so an axisymmetric l = 2 oscillation about y shows at
    its own frequency; second moments of a surface perturbation see only l = 2 at first order.
    """
    c = second_moments(x)
    return float(math.sqrt(c[1, 1] / (0.5 * (c[0, 0] + c[2, 2]))))


def principal_axis_ratio(x: np.ndarray) -> float:
    """sqrt(largest / smallest eigenvalue of the second moments) (>= 1)."""
    ev = np.linalg.eigvalsh(second_moments(x))
    return float(math.sqrt(ev[-1] / max(ev[0], 1e-30)))


_AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float64)
_DIAGS = np.array([[sx, sy, sz] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)], np.float64)
_DIAGS /= math.sqrt(3)


def cube_extent_ratio(x: np.ndarray) -> float:
    """Mean extent along the 8 cube diagonals over the mean extent along the 6 axes.

    sqrt(3) = 1.732 for an axis-aligned cube of particles, 1 for a sphere. (A cube's second
    moments are isotropic, so an eigenvalue ratio cannot see the cube turning round.)
    """
    d = np.asarray(x, np.float64) - centroid(x)
    ext_axes = (d @ _AXES.T).max(axis=0).mean()
    ext_diag = (d @ _DIAGS.T).max(axis=0).mean()
    return float(ext_diag / ext_axes)


def equivalent_radius(n: int, spacing: float) -> float:
    """Radius of the sphere holding n lattice cells of volume spacing^3."""
    return (3.0 * n * spacing**3 / (4.0 * math.pi)) ** (1.0 / 3.0)


def thin(values: list, keep: int = 200) -> list:
    """Every k-th element so at most about `keep` remain (for plots in the JSON)."""
    if len(values) <= keep:
        return list(values)
    k = math.ceil(len(values) / keep)
    return list(values[::k])
