"""The stability matrix: stiff, extreme and degenerate set-ups.

Each entry either passes (runs to its end with finite values, no particle through a wall, no
silent explosion: max density ratio < 2, max speed under the entry's bound, and for closed
scenes with gravity no energy gain over 5 % of g times the fluid's height) or is refused with a
clear message (sim.ConfigError at build, sim.SimError while running, or ValueError from the
set-up). A refusal is ok only for the entries that may refuse (fixed steps above the limit and
degenerate inputs); for an entry written to run it is a failure ("a run was expected"). Every
entry runs at cfl = 0.4; those written to run also at the shipped scenes' cfl = 0.6 (suffix
_cfl0.6). Recorded for every entry: max density ratio, max speed, energy drift, leaked particles,
the time steps chosen and what limited them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from app.validation.common import G

RHO = 1000.0
DEFAULT_K = 100.0  # sim.PhysicsConfig's default stiffness


@dataclass
class Entry:
    name: str
    scene: Callable[[], dict]
    t_end: float  # simulated seconds (or None with min_steps)
    frame: float = 1.0 / 60.0
    may_refuse: bool = False
    energy_gate: bool = False
    vmax_bound: float = 10.0
    control: Callable | None = None  # control(t) -> sim.Control
    setup: Callable | None = None  # setup(fluid)
    min_steps: int = 0  # run until at least this many steps (the long run)
    sample_every: int = 1
    note: str = ""
    quick_scale: float = 0.5  # share of t_end run by --quick
    cfl: float = 0.4  # physics.cfl of the entry's scene


CFL_VALUES = (0.4, 0.6)  # sim's default and the shipped scenes' (app/scenes/glass.toml, kiosk-cpu.toml)


# --- base scenes -----------------------------------------------------------------------------

def tank(stiffness: float = DEFAULT_K, dt=None, spacing: float = 0.015, block=None) -> dict:
    """A small dam break: a 0.12 x 0.15 x 0.12 m block at one end of a 0.3 x 0.25 x 0.12 m box."""
    phys = {"stiffness": stiffness, "gravity": [0.0, -G, 0.0], "xsph": 0.1}
    if dt is not None:
        phys["dt"] = dt
    fl = {"spacing": spacing}
    b = block if block is not None else {"min": [-0.15, 0.0, -0.06], "max": [-0.03, 0.15, 0.06]}
    if b:
        fl["box"] = [b]
    return {"physics": phys, "fluid": fl,
            "container": {"type": "box", "position": [0.0, 0.125, 0.0], "size": [0.3, 0.25, 0.12]},
            "world": {"min": [-0.2, -0.02, -0.1], "max": [0.2, 0.3, 0.1]}}


def glass(container: str = "glass") -> dict:
    """Water 5 cm deep in a glass of radius 5 cm (or a 12 cm box), room to move in the world."""
    sc = {"physics": {"gravity": [0.0, -G, 0.0], "xsph": 0.1, "viscosity": 0.01},
          "fluid": {"spacing": 0.007},
          "world": {"min": [-0.25, -0.02, -0.25], "max": [0.25, 0.3, 0.25]}}
    if container == "glass":
        sc["container"] = {"type": "glass", "position": [0.0, 0.0, 0.0], "radius": 0.05, "height": 0.12}
        sc["fluid"]["cylinder"] = [{"center": [0.0, 0.0, 0.0], "radius": 0.045, "height": 0.05}]
    else:
        sc["container"] = {"type": "box", "position": [0.0, 0.075, 0.0], "size": [0.12, 0.15, 0.12]}
        sc["fluid"]["spacing"] = 0.009
        sc["fluid"]["box"] = [{"min": [-0.06, 0.0, -0.06], "max": [0.06, 0.05, 0.06]}]
    return sc


DROP_R = 0.01
DROP_SIGMA = 0.0728
DROP_MU = 0.0256


def drop(sigma: float = DROP_SIGMA, mu: float = DROP_MU, stiffness: float = 4.0) -> dict:
    """A 1 cm drop in zero gravity, c = 2 m/s (the drop cases' set-up, coarsest level)."""
    return {"physics": {"stiffness": stiffness, "surface_tension": sigma, "viscosity": mu,
                        "gravity": [0.0, 0.0, 0.0]},
            "fluid": {"spacing": DROP_R / 6, "sphere": [{"center": [0.0, 0.0, 0.0], "radius": DROP_R}]},
            "container": {"type": "none"},
            "world": {"min": [-4 * DROP_R] * 3, "max": [4 * DROP_R] * 3}}


def drop_vbound(sigma: float) -> float:
    return 10.0 * math.sqrt(max(sigma, DROP_SIGMA) / (RHO * DROP_R)) + 0.1


def cfl_dt(stiffness: float, spacing: float = 0.015, cfl: float = 0.4) -> float:
    """The acoustic limit at rest, cfl * (h/2) / c with h = 2 spacings (sim.fluid's formula)."""
    return cfl * spacing / math.sqrt(stiffness)


# --- container motions -----------------------------------------------------------------------

def _control(**kw):
    import sim

    return sim.Control(**kw)


def teleport(t: float):
    """Rest, jump by the glass's width (0.1 m) in one frame at 0.1 s, jump back at 0.25 s."""
    x = 0.1 if 0.1 <= t + 1e-9 < 0.25 else 0.0
    return _control(container_position=(x, 0.0, 0.0))


SHAKE_F = 8.0
SHAKE_A = 10.0 * G / (2 * math.pi * SHAKE_F) ** 2


def shake(t: float):
    """Sideways shaking at 8 Hz with a peak acceleration of 10 g."""
    return _control(container_position=(SHAKE_A * math.sin(2 * math.pi * SHAKE_F * t), 0.0, 0.0))


SPIN_RATE = 4.0 * math.pi


def spin(t: float):
    """The box turned about the vertical at 2 turns per second."""
    return _control(container_position=(0.0, 0.075, 0.0), container_yaw=SPIN_RATE * t)


def jitter_track(frames: int, fps: float, seed: int = 7) -> np.ndarray:
    """A hand-driven glass path with tracking noise: a slow sweep, 1 cm Gaussian jitter per frame,
    and every 15th frame a one-frame glitch of 6 cm (a lost or swapped hand). Seeded."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / fps
    xy = np.stack([0.08 * np.sin(2 * math.pi * 0.5 * t), np.zeros_like(t),
                   0.04 * np.sin(2 * math.pi * 0.3 * t)], 1)
    xy[:, [0, 2]] += rng.normal(0.0, 0.01, (frames, 2))
    glitch = np.arange(frames) % 15 == 14
    xy[glitch, 0] += rng.choice([-0.06, 0.06], glitch.sum())
    return xy


_JITTER = jitter_track(61, 30.0)


def jitter(t: float):
    k = min(len(_JITTER) - 1, round(t * 30.0))
    return _control(container_position=tuple(float(c) for c in _JITTER[k]))


def one_point(fluid) -> None:
    """Put every particle at one point (sim must refuse or cope)."""
    n = fluid.n
    fluid.set_particles(np.zeros((n, 3), np.float32) + np.array([0.0, 0.1, 0.0], np.float32))


# --- the matrix ------------------------------------------------------------------------------

def entries(quick: bool = False) -> list[Entry]:
    e: list[Entry] = []
    for mult in (1, 10, 100):
        k = DEFAULT_K * mult
        e.append(Entry(f"stiff_K_x{mult}", lambda k=k: tank(k), 0.3, energy_gate=True,
                       note=f"K = {k:g} m^2/s^2, dt auto"))
        e.append(Entry(f"stiff_K_x{mult}_fixed_dt_2x_cfl", lambda k=k: tank(k, dt=2 * cfl_dt(k)), 0.3,
                       may_refuse=True, energy_gate=True, note=f"K = {k:g}, dt = {2 * cfl_dt(k):.3g} s"))
    # K raised with sigma (sim.config refuses K = 4 here: the Laplace pressure would compress a
    # kernel-sized droplet by 109 %); at K = 100 the drop is compressed by 1.5 %, and the capillary
    # and acoustic limits are close
    e.append(Entry("surface_tension_x100", lambda: drop(sigma=100 * DROP_SIGMA, stiffness=100.0), 0.05,
                   vmax_bound=drop_vbound(100 * DROP_SIGMA),
                   note="sigma = 7.28 N/m, K = 100: capillary limit"))
    e.append(Entry("surface_tension_x100_soft", lambda: drop(sigma=100 * DROP_SIGMA), 0.05, may_refuse=True,
                   vmax_bound=drop_vbound(100 * DROP_SIGMA), note="sigma = 7.28 N/m at K = 4: refused"))
    e.append(Entry("viscosity_x100", lambda: drop(mu=100 * DROP_MU), 0.05, vmax_bound=drop_vbound(DROP_SIGMA),
                   note="mu = 2.56 Pa s: viscous limit"))
    e.append(Entry("sigma_0_mu_0", lambda: drop(sigma=0.0, mu=0.0), 0.05, vmax_bound=drop_vbound(0.0),
                   note="no surface tension, no viscosity"))
    e.append(Entry("container_teleport", glass, 0.8, vmax_bound=30.0, control=teleport,
                   note="glass moved by its width (0.1 m) in one frame, and back"))
    e.append(Entry("container_shake_10g", glass, 0.5, frame=1 / 120, vmax_bound=20.0, control=shake,
                   note=f"8 Hz, amplitude {SHAKE_A * 100:.2f} cm, peak 10 g"))
    e.append(Entry("container_spin", lambda: glass("box"), 0.5, vmax_bound=20.0, control=spin,
                   note="box turned at 2 turns/s"))
    e.append(Entry("tracking_jitter", glass, 2.0, frame=1 / 30, vmax_bound=30.0, control=jitter,
                   quick_scale=0.3,
                   note="synthetic noisy hand track (seed 7): 1 cm jitter, 6 cm glitches"))
    e.append(Entry("zero_particles", lambda: tank(block={}), 0.1, may_refuse=True, note="no fluid"))
    e.append(Entry("one_particle", lambda: tank(block={"min": [-0.0075, 0.1, -0.0075],
                                                        "max": [0.0075, 0.115, 0.0075]}),
                   0.3, may_refuse=True, energy_gate=False, note="a single particle falling to the floor"))
    e.append(Entry("all_at_one_point", tank, 0.1, may_refuse=True, setup=one_point,
                   note="every particle placed at one point"))
    e.append(Entry("overlapping_wall",
                   lambda: tank(block={"min": [-0.18, 0.0, -0.06], "max": [-0.06, 0.15, 0.06]}),
                   0.3, may_refuse=True, vmax_bound=10.0, note="the block starts 2 spacings through a wall"))
    steps = 1_000 if quick else 100_000
    e.append(Entry(f"long_run_{steps}_steps",
                   lambda: tank(spacing=0.02, block={"min": [-0.15, 0.0, -0.05], "max": [-0.05, 0.1, 0.05]}),
                   0.0, frame=0.05, energy_gate=True, min_steps=steps, sample_every=20,
                   note=f"{steps} steps, energy bounded"))
    # the entries written to run, again at the shipped scenes' larger step
    e += [replace(x, name=f"{x.name}_cfl{c:g}", cfl=c, note=f"{x.note}; cfl {c:g}")
          for c in CFL_VALUES[1:] for x in e if not x.may_refuse]
    return e


def entry_names(quick: bool = False) -> list[str]:
    return [x.name for x in entries(quick)]


# --- measuring -------------------------------------------------------------------------------

def leaked(x: np.ndarray, container: dict, spacing: float) -> int:
    """Particles more than a quarter spacing outside the container's walls."""
    kind = container.get("kind", "none")
    if kind == "none" or len(x) == 0:
        return 0
    tol = 0.25 * spacing
    p = np.asarray(container["position"], np.float64)
    d = np.asarray(x, np.float64) - p
    yaw = float(container.get("yaw", 0.0))
    c, s = math.cos(yaw), math.sin(yaw)
    # world -> container frame: rotate about +y by -yaw (sim.walls.rotate_y convention)
    lx = c * d[:, 0] - s * d[:, 2]
    lz = s * d[:, 0] + c * d[:, 2]
    if kind == "glass":
        out = (np.hypot(lx, lz) > container["radius"] + tol) | (d[:, 1] < -tol)
    else:
        half = 0.5 * np.asarray(container["size"], np.float64)
        out = (np.abs(lx) > half[0] + tol) | (np.abs(d[:, 1]) > half[1] + tol) | (np.abs(lz) > half[2] + tol)
    return int(out.sum())


def energy(x: np.ndarray, v: np.ndarray, gravity) -> float:
    """Kinetic plus potential energy per unit mass (mean over particles)."""
    x = np.asarray(x, np.float64)
    v = np.asarray(v, np.float64)
    g = np.asarray(gravity, np.float64)
    return float(np.mean(0.5 * (v * v).sum(1) - x @ g))


def run_entry(entry: Entry, quick: bool = False) -> dict:
    """Run one entry (quick: its shortened version); returns {"case", "ok", "status", "detail", ...}."""
    import sim

    out = {"case": entry.name, "note": entry.note}
    t0 = time.perf_counter()
    try:
        scene = entry.scene()
        scene["physics"] = {**scene.get("physics", {}), "cfl": entry.cfl}
        cfg = sim.PhysicsConfig.from_scene(scene)
        fluid = sim.build(cfg)
        if entry.setup is not None:
            entry.setup(fluid)
    except (sim.ConfigError, sim.SimError, ValueError) as e:
        return _refused(out, entry, e, t0)
    n = fluid.n
    out["particles"] = n
    rho0 = cfg.rest_density
    st = fluid.state()
    e0 = energy(st.positions, st.velocities, cfg.gravity) if n else 0.0
    height = float(np.ptp(st.positions[:, 1]) + cfg.spacing) if n else 0.0
    m = _start_metrics(st, cfg, n)
    t_end = entry.t_end * (entry.quick_scale if quick else 1.0)
    frames = max(1, round(t_end / entry.frame)) if t_end > 0 else None
    k = 0

    def more() -> bool:
        if frames is not None:
            return k < frames
        return fluid.stats()["steps"] < entry.min_steps

    try:
        while more():
            k += 1
            t = k * entry.frame
            fluid.advance(entry.frame, entry.control(t) if entry.control else None)
            s = fluid.stats()
            if s["substeps"]:
                m["dt_min"] = s["dt"] if m["dt_min"] is None else min(m["dt_min"], s["dt"])
                m["dt_max"] = s["dt"] if m["dt_max"] is None else max(m["dt_max"], s["dt"])
                m["dt_limits"].add(s["dt_limit"])
            m["max_speed"] = max(m["max_speed"], float(s["max_speed"]))
            if n and (k % entry.sample_every == 0):
                _sample(fluid.state(), m, cfg, rho0, e0)
    except (sim.SimError, ValueError) as e:
        m["steps"] = fluid.stats()["steps"]
        out.update(_metrics(m))
        return _refused(out, entry, e, t0)
    if n:
        _sample(fluid.state(), m, cfg, rho0, e0)
    m["steps"] = fluid.stats()["steps"]
    _scale_energy(m, cfg.gravity, height)
    out.update(_metrics(m))
    problems = _problems(m, entry)
    out["wall_s"] = round(time.perf_counter() - t0, 3)
    out["status"] = "failed" if problems else "passed"
    out["ok"] = not problems
    out["detail"] = ("; ".join(problems) + " | " if problems else "") + _summary(out)
    return out


def _start_metrics(st, cfg, n: int) -> dict:
    # leaks count from the first frame on; particles the scene itself puts outside are reported apart
    return {"max_density_ratio": float(st.densities.max() / cfg.rest_density) if n else 0.0, "max_speed": 0.0,
            "energy_drift": 0.0, "energy_end": 0.0, "leaked": 0,
            "outside_at_start": leaked(st.positions, st.container, cfg.spacing), "finite": True,
            "dt_min": None, "dt_max": None, "dt_limits": set(), "steps": 0}


def _scale_energy(m: dict, gravity, height: float) -> None:
    """Energy drift in units of g * fluid height where there is gravity, else per unit mass."""
    g = float(np.linalg.norm(gravity))
    if height > 0 and g > 0:
        m["energy_drift"] /= g * height
        m["energy_end"] /= g * height
        m["energy_scale"] = "g * fluid height"
    else:
        m["energy_scale"] = "per unit mass (J/kg)"


def _problems(m: dict, entry: Entry) -> list[str]:
    problems = []
    if not m["finite"]:
        problems.append("non-finite values without a SimError")
    if m["leaked"]:
        problems.append(f"{m['leaked']} particles through a wall")
    if m["max_density_ratio"] >= 2.0:
        problems.append(f"density ratio {m['max_density_ratio']:.3g}")
    if m["max_speed"] > entry.vmax_bound:
        problems.append(f"max speed {m['max_speed']:.3g} m/s above {entry.vmax_bound:.3g}")
    if entry.energy_gate and m["energy_drift"] > 0.05:
        problems.append(f"energy gained {m['energy_drift']:.3g} of g*height")
    return problems


def _sample(st, m: dict, cfg, rho0: float, e0: float) -> None:
    x, v = st.positions, st.velocities
    if not (np.isfinite(x).all() and np.isfinite(v).all() and np.isfinite(st.densities).all()):
        m["finite"] = False
        return
    m["max_density_ratio"] = max(m["max_density_ratio"], float(st.densities.max() / rho0))
    m["max_speed"] = max(m["max_speed"], float(np.sqrt((v.astype(np.float64) ** 2).sum(1).max())))
    m["energy_end"] = energy(x, v, cfg.gravity) - e0
    m["energy_drift"] = max(m["energy_drift"], m["energy_end"])
    m["leaked"] = max(m["leaked"], leaked(x, st.container, cfg.spacing))


def _metrics(m: dict) -> dict:
    r = dict(m)
    r["dt_limits"] = sorted(m["dt_limits"])
    return r


def _refused(out: dict, entry: Entry, e: Exception, t0: float) -> dict:
    msg = f"{type(e).__name__}: {e}"
    out["wall_s"] = round(time.perf_counter() - t0, 3)
    # Passed, or refused with a clear message where refusing is allowed. An entry written to run
    # (the stiff K x n with dt auto, sigma/mu x 100, the container motions, the long run) that is
    # refused has failed: the set-up it stands for would not run in the kiosk either.
    out["status"] = "refused"
    out["ok"] = entry.may_refuse and bool(str(e).strip())
    out["expected"] = "run or refuse" if entry.may_refuse else "run"
    out["detail"] = ("refused: " if entry.may_refuse else "refused (a run was expected): ") + msg
    return out


def _summary(o: dict) -> str:
    dt = "-" if o.get("dt_min") is None else f"{o['dt_min']:.3g}..{o['dt_max']:.3g} s"
    return (f"{o.get('particles', 0)} particles, {o.get('steps', 0)} steps, dt {dt} "
            f"({', '.join(o.get('dt_limits', [])) or '-'}), "
            f"rho_max/rho0 {o.get('max_density_ratio', 0):.3f}, "
            f"v_max {o.get('max_speed', 0):.3g} m/s, energy gain max {o.get('energy_drift', 0):+.3g} "
            f"end {o.get('energy_end', 0):+.3g} ({o.get('energy_scale', '')}), leaked {o.get('leaked', 0)}"
            + (f", {o['outside_at_start']} placed outside at start" if o.get("outside_at_start") else ""))
