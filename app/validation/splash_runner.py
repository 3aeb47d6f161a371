"""Runs one SPlisHSPlasH scene headless and records its timing (and a dam-break front).

Executed by app/peer.py with the peer's Python (a separate environment holding
pysplishsplash==2.19.0), so it imports nothing from this project:

    python splash_runner.py SPEC_JSON OUT_JSON

SPEC: {"scene": SPlisHSPlasH scene dict, "stop_at": s, "front": {"a", "x0", "band"} | null,
       "sample_every": s, "max_steps": n | null}
Model files named without a folder (e.g. "UnitBox.obj") are taken from the wheel's data folder.
"""

import json
import os
import statistics
import sys
import tempfile
import time


def _model(name):
    if os.path.isabs(name) and os.path.exists(name):
        return name
    base = os.path.basename(name)
    for d in (os.path.join(os.path.dirname(sys.executable), "data", "models"),
              os.path.join(sys.prefix, "bin", "data", "models")):
        p = os.path.join(d, base)
        if os.path.exists(p):
            return p
    raise FileNotFoundError(f"SPlisHSPlasH model {base} not found next to {sys.executable}")


def _write_scene(scene: dict) -> tuple[str, str]:
    """The scene file in a fresh folder, its rigid bodies' models resolved; (folder, path)."""
    for rb in scene.get("RigidBodies", []):
        rb["geometryFile"] = _model(rb["geometryFile"])
    work = tempfile.mkdtemp(prefix="splash-")
    scene_path = os.path.join(work, "scene.json")
    with open(scene_path, "w") as f:
        json.dump(scene, f)
    return work, scene_path


def _result(st: dict, w: list[float], dts: list[float], samples: list[dict]) -> dict:
    return {"particles": st["n"], "steps": len(w), "step_wall_s": sum(w),
            "ms_per_step": 1000 * sum(w) / max(1, len(w)),
            "median_ms_per_step": 1000 * statistics.median(w) if w else None,
            "dt_mean": statistics.mean(dts) if dts else None, "initial_extent": st["x0"],
            "samples": samples, "omp_threads": os.environ.get("OMP_NUM_THREADS"),
            "loadavg": open("/proc/loadavg").read().split()[0]}


def main():
    spec = json.load(open(sys.argv[1]))
    out_path = sys.argv[2]
    import numpy as np
    import pysplishsplash as sph

    work, scene_path = _write_scene(spec["scene"])
    base = sph.Exec.SimulatorBase()
    base.init(["splash", "--no-gui", "--no-initial-pause", "--stopAt", str(spec["stop_at"]),
               "--output-dir", os.path.join(work, "out"), scene_path], "splash")
    front = spec.get("front")
    every = spec.get("sample_every") or 0.005
    max_steps = spec.get("max_steps")
    st = {"last": None, "next": 0.0, "n": None, "x0": None}
    step_wall, dts, samples = [], [], []

    def cb():
        t_in = time.perf_counter()
        if st["last"] is not None:
            step_wall.append(t_in - st["last"])
        tm = sph.TimeManager.getCurrent()
        t = tm.getTime()
        dts.append(tm.getTimeStepSize())
        if st["n"] is None or (front and t >= st["next"]):
            fm = sph.Simulation.getCurrent().getFluidModel(0)
            n = fm.numActiveParticles()
            x = np.asarray(fm.getFieldBuffer("position")).reshape(-1, 3)[:n]
            if st["n"] is None:
                st["n"] = int(n)
                st["x0"] = {"min": x.min(0).tolist(), "max": x.max(0).tolist()}
            if front and t >= st["next"]:
                xr = x[:, 0] - front["x0"]
                band = x[:, 1] < front["band"]
                z = (xr[band].max() if band.any() else xr.max()) / front["a"]
                rho = np.asarray(fm.getFieldBuffer("density"))[:n]
                v = np.asarray(fm.getFieldBuffer("velocity")).reshape(-1, 3)[:n]
                samples.append({"t": float(t), "Z": float(z), "rho_max": float(rho.max()),
                                "vmax": float(np.sqrt((v * v).sum(1).max()))})
                st["next"] += every
        st["last"] = time.perf_counter()
        if max_steps and len(step_wall) >= max_steps:
            finish()

    def finish():
        w = step_wall[:max_steps] if max_steps else step_wall
        res = _result(st, w, dts, samples)
        with open(out_path + ".part", "w") as f:
            json.dump(res, f)
        os.replace(out_path + ".part", out_path)
        sys.stdout.flush()
        os._exit(0)  # the library's teardown is not needed (and not always clean)

    base.setTimeStepCB(cb)
    base.run()
    finish()


if __name__ == "__main__":
    main()
