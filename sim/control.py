"""What the app tells the simulation each frame (pure data, no Taichi)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Control:
    """Input for one `Fluid.advance` call.

    container_position: where the container's reference point (glass: bottom centre; box: centre)
        should be at the end of the frame, in scene units (m). The walls move there on a straight
        line over the frame, at the velocity that implies. None keeps the container where it is.
    container_yaw: rotation of the container about the vertical axis (rad) at the end of the frame.
    force: extra uniform acceleration (m/s^2) on every particle, for scenes with external_force.
    radial_center / radial_strength / radial_radius: an extra acceleration pointing away from
        radial_center (negative strength pulls), strength in m/s^2 at the centre falling linearly
        to zero at radial_radius.
    """

    container_position: tuple[float, float, float] | None = None
    container_yaw: float | None = None
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radial_center: tuple[float, float, float] | None = None
    radial_strength: float = 0.0
    radial_radius: float = 0.0
