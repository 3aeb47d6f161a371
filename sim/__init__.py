"""SPH fluid (paper section 3): kernels, neighbour grid, solver step, containers, time steps.

Public API:
    cfg = PhysicsConfig.from_scene(scene_dict)   # pure Python, checks the scene's physics
    fluid = build(cfg)                           # allocates and compiles (initialises Taichi)
    fluid.advance(frame_interval, Control(...))  # adaptive substeps over one frame
    fluid.state() -> FluidState                  # numpy arrays for the renderer and tests
    fluid.stats() -> dict                        # substeps, dt, max speed, density error, timers
    fluid.reset()
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sim.config import PhysicsConfig
from sim.control import Control
from sim.errors import ConfigError, SimError
from sim.state import FluidState

if TYPE_CHECKING:
    from sim.fluid import Fluid

__all__ = ["PhysicsConfig", "Control", "ConfigError", "SimError", "FluidState", "build"]


def build(cfg: PhysicsConfig | dict, backend: str | None = None) -> Fluid:
    """Build a fluid from a PhysicsConfig or a whole scene dict."""
    from sim import backend as _backend
    from sim.fluid import Fluid

    if isinstance(cfg, dict):
        cfg = PhysicsConfig.from_scene(cfg)
    _backend.init(backend)
    return Fluid(cfg)
