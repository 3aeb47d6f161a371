"""Where a ray inside the water leaves the container (render.exits), against the geometry by hand."""

import math

import numpy as np
import pytest
import taichi as ti

from render import exits
from sim import backend

backend.init()


@ti.kernel
def _exit(o: ti.math.vec3, d: ti.math.vec3, kind: ti.i32, cpos: ti.math.vec3, cyaw: ti.f32, crad: ti.f32,
          cheight: ti.f32, csize: ti.math.vec3, res: ti.types.ndarray(dtype=ti.f32, ndim=1)):
    t, n, side = exits.container_exit(o, d, kind, cpos, cyaw, crad, cheight, csize)
    res[0] = t
    for k in ti.static(range(3)):
        res[1 + k] = n[k]
    res[4] = side


def container_exit(o, d, kind, cpos=(0.0, 0.0, 0.0), yaw=0.0, radius=0.0, height=0.0, size=(0.0, 0.0, 0.0)):
    res = np.zeros(5, np.float32)
    d = np.asarray(d, np.float64) / np.linalg.norm(d)
    _exit(ti.Vector(o), ti.Vector(d), kind, ti.Vector(cpos), yaw, radius, height, ti.Vector(size), res)
    return float(res[0]), res[1:4], int(res[4])


def test_glass_wall_base_and_open_top():
    cpos = (0.1, 0.0, -0.05)
    kw = dict(cpos=cpos, radius=0.06, height=0.15)
    t, n, side = container_exit((0.1, 0.05, -0.05), (1.0, -0.1, 0.0), exits.KIND_GLASS, **kw)
    assert side == exits.EXIT_WALL
    assert t * (1 / math.sqrt(1.01)) == pytest.approx(0.06, abs=1e-5)  # 6 cm across in x
    assert n == pytest.approx([1.0, 0.0, 0.0], abs=1e-5)
    t, n, side = container_exit((0.1, 0.05, -0.05), (0.1, -1.0, 0.2), exits.KIND_GLASS, **kw)
    assert side == exits.EXIT_BASE and n == pytest.approx([0.0, -1.0, 0.0])
    assert t * (1.0 / math.sqrt(1.05)) == pytest.approx(0.05, abs=1e-5)
    _, _, side = container_exit((0.1, 0.05, -0.05), (0.1, 1.0, 0.0), exits.KIND_GLASS, **kw)
    assert side == exits.EXIT_NONE  # out through the open top: no wall to stop at


def test_turned_box_walls_floor_and_open_top():
    yaw = 0.5
    kw = dict(cpos=(0.0, 0.07, 0.0), yaw=yaw, size=(0.14, 0.14, 0.12))
    # along the box's own +x axis (world = R(yaw) local): the +x face, 7 cm from the centre
    ax = (math.cos(yaw), 0.0, -math.sin(yaw))
    t, n, side = container_exit((0.0, 0.07, 0.0), ax, exits.KIND_BOX, **kw)
    assert side == exits.EXIT_WALL and t == pytest.approx(0.07, abs=1e-5)
    assert n == pytest.approx(ax, abs=1e-5)
    t, n, side = container_exit((0.0, 0.07, 0.0), (0.0, -1.0, 0.0), exits.KIND_BOX, **kw)
    assert side == exits.EXIT_BASE and t == pytest.approx(0.07, abs=1e-5)
    _, _, side = container_exit((0.0, 0.07, 0.0), (0.0, 1.0, 0.0), exits.KIND_BOX, **kw)
    assert side == exits.EXIT_NONE
    _, _, side = container_exit((0.0, 0.07, 0.0), (0.0, 1.0, 0.0), exits.KIND_NONE)
    assert side == exits.EXIT_NONE
