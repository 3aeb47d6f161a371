"""Ray-traced water (paper section 4): density volume, one-pass ray caster, environment, HUD.

Public API:
    rc = RenderConfig.from_scene(scene_dict)   # pure Python: [render] [camera] [environment]
    r = Renderer(rc, spacing)                  # allocates and compiles (initialises Taichi)
    img = r.frame(positions (N, 3), container dict | None) -> (H, W, 3) uint8 RGB
`import render` and `render.config` do not import Taichi; `Renderer` loads it on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import sim.backend  # noqa: F401  (sets Taichi's quiet, offline environment before any import of it)
from render.config import RenderConfig, RenderConfigError

if TYPE_CHECKING:
    from render.renderer import Renderer

__all__ = ["RenderConfig", "RenderConfigError", "Renderer"]


def __getattr__(name: str):
    if name == "Renderer":
        from render.renderer import Renderer

        return Renderer
    raise AttributeError(f"module 'render' has no attribute {name!r}")
