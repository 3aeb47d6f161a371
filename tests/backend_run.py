"""Runs a small scene on the backend named by WATERDROP_BACKEND and saves what came out.

    python tests/backend_run.py SCENE.toml OUT.npz

A subprocess of the backend comparison (tests/test_vulkan_backend.py): Taichi is initialised
once per process, so each backend gets a process of its own. The glass is dragged along a fixed
path, so the container code runs too. Saves positions, densities, the picture and the backend.
"""

from __future__ import annotations

import sys
import time

import numpy as np

FRAMES = 12


def main(scene_path: str, out: str) -> int:
    import sim
    from app import scene as scenes
    from app import wiring
    from sim import backend

    name = backend.init()  # WATERDROP_BACKEND decides; a failure here is the test's message
    sc = scenes.load(scene_path)
    parts = wiring.build_parts(sc, size=(96, 54))
    fluid = parts.fluid
    t0 = time.perf_counter()
    for i in range(FRAMES):
        x = 0.03 * np.sin(2 * np.pi * i / FRAMES)  # the glass slides left and right
        fluid.advance(1 / 30, sim.Control(container_position=(float(x), 0.0, 0.0)))
    state = fluid.state()
    img = parts.renderer.frame(state.positions, state.container)
    np.savez(out, positions=state.positions, densities=state.densities, image=img,
             backend=np.array(name), seconds=np.float64(time.perf_counter() - t0),
             substeps=np.int64(fluid.stats().get("substeps", 0)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
