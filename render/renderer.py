"""The renderer: owns every Taichi field, builds the density volume and ray casts one frame."""

from __future__ import annotations

import time

import numpy as np
import taichi as ti

from render import environment, shadow, studio, tracer, volume
from render.camera import CameraBasis, Follow, ScreenRect
from render.config import RenderConfig
from sim import backend

CONTAINER_KINDS = {"none": tracer.KIND_NONE, "glass": tracer.KIND_GLASS, "box": tracer.KIND_BOX}


def check_positions(positions) -> np.ndarray:
    """(N, 3) finite float32 positions, contiguous; ValueError otherwise."""
    p = np.asarray(positions)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions: expected an (N, 3) array, got shape {p.shape}")
    p = np.ascontiguousarray(p, dtype=np.float32)
    if np.isfinite(p).all():  # the common case, without the slower per-row test
        return p
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise ValueError(f"positions: {int(bad.sum())} particle(s) have NaN or infinite coordinates "
                         f"(first: particle {first})")
    return p


def bounds(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis (min, max) of (N, 3) points, N > 0: column by column, several times faster than
    reducing the (N, 3) array over its first axis."""
    return (np.array([p[:, k].min() for k in range(3)], np.float32),
            np.array([p[:, k].max() for k in range(3)], np.float32))


def container_args(container: dict | None) -> tuple:
    """Kernel arguments (kind, position, yaw, radius, height, size) of a container dict."""
    if not container:
        return tracer.KIND_NONE, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, 0.0)
    kind = container.get("kind", "none")
    if kind not in CONTAINER_KINDS:
        raise ValueError(f"container.kind: expected glass, box or none, got {kind!r}")
    if kind == "none":
        return tracer.KIND_NONE, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, 0.0)
    try:
        pos = tuple(float(v) for v in container["position"])
        yaw = float(container.get("yaw", 0.0))
        radius = float(container.get("radius", 0.0))
        height = float(container.get("height", 0.0))
        size = tuple(float(v) for v in container.get("size", (0.0, 0.0, 0.0)))
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"container: expected position (x, y, z), yaw, radius, height, size: {e}") from None
    vals = (*pos, yaw, radius, height, *size)
    if len(pos) != 3 or len(size) != 3 or not np.isfinite(vals).all():
        raise ValueError(f"container: position and size need 3 finite numbers, got {container!r}")
    if kind == "glass" and (radius <= 0.0 or height <= 0.0):
        raise ValueError(f"container: a glass needs radius > 0 and height > 0, got {radius}, {height}")
    if kind == "box" and min(size) <= 0.0:
        raise ValueError(f"container: a box needs a size > 0 on every axis, got {size}")
    return CONTAINER_KINDS[kind], pos, yaw, radius, height, size


class Renderer:
    """Ray-traced water for one scene: `frame(positions, container)` -> (H, W, 3) uint8 RGB."""

    def __init__(self, rc: RenderConfig, spacing: float, tiles: bool = True) -> None:
        """tiles=False turns off the per-tile depth ranges (a slower check of that skipping)."""
        if not spacing > 0.0:
            raise ValueError(f"spacing: expected a particle spacing > 0 (m), got {spacing!r}")
        backend.init()
        self.rc = rc
        self.spacing = float(spacing)
        self.width, self.height = rc.width, rc.height
        self.timings = {"ms_volume": 0.0, "ms_raycast": 0.0}

        env = environment.load_cube(rc.environment)
        self.env = ti.Vector.ndarray(3, ti.f32, shape=env.shape[:3])
        self.env.from_numpy(env)
        self.bg = ti.Vector.ndarray(3, ti.f32, shape=(self.height, self.width))
        self.bg8 = ti.ndarray(ti.u8, shape=(self.height, self.width, 3))  # the same as the picture's bytes
        g = rc.max_grid
        cells = g * g * g
        nb = -(-g // volume.BLOCK)
        self.counts = ti.ndarray(ti.i32, shape=cells)
        self.tmp_a = ti.ndarray(ti.f32, shape=cells)
        self.tmp_b = ti.ndarray(ti.f32, shape=cells)
        self.dens = ti.ndarray(ti.f32, shape=cells)
        self.grad = ti.Vector.ndarray(3, ti.f32, shape=cells)
        self.occ = ti.ndarray(ti.i32, shape=nb * nb * nb)  # i32: 8-bit storage is optional on Vulkan
        nc = -(-g // volume.CELL)
        self.cells = ti.ndarray(ti.i32, shape=nc * nc * nc)
        self.weights = ti.ndarray(ti.f32, shape=2 * volume.MAX_RADIUS + 1)
        self._weights_key = None
        self.use_tiles = tiles
        self.n_tiles = (-(-self.width // tracer.TILE)) * (-(-self.height // tracer.TILE))
        self.tmin = ti.ndarray(ti.i32, shape=self.n_tiles)  # float bit patterns, see tracer.clear_tiles
        self.tmax = ti.ndarray(ti.i32, shape=self.n_tiles)
        self.shadow = ti.ndarray(ti.f32, shape=(shadow.SIZE, shadow.SIZE))
        self._fp = np.zeros(tracer.FP_SIZE, np.float32)
        self._ip = np.zeros(tracer.IP_SIZE, np.int32)
        e = rc.environment
        self._fp[studio.FP_TABLE_ON] = float(e.has_table)
        self._fp[studio.FP_TABLE_Y] = e.table_height
        self._fp[studio.FP_TILE] = e.tile
        self._follow = Follow(rc.camera) if rc.camera.follow == "water" else None
        self.keep_clear: ScreenRect | None = None  # the last frame's water and container
        self.set_camera(rc.camera)
        self._plan = None
        self._no_fluid = volume.plan_grid(np.zeros(3), np.zeros(3), self.spacing, rc.voxel, rc.smoothing,
                                          rc.max_grid)
        # Compile now, so the first real frame is not slow.
        self.frame(np.zeros((0, 3), np.float32), None)
        s = self.spacing
        self.frame(np.array([[0.0, 0.0, 0.0], [s, 0.0, 0.0]], np.float32), None)

    def set_camera(self, cam) -> None:
        self.camera = CameraBasis.from_config(cam)
        c = self.camera
        fp = self._fp
        fp[tracer.FP_EYE:tracer.FP_EYE + 3] = c.eye
        fp[tracer.FP_FWD:tracer.FP_FWD + 3] = c.fwd
        fp[tracer.FP_RIGHT:tracer.FP_RIGHT + 3] = c.right
        fp[tracer.FP_UP:tracer.FP_UP + 3] = c.up
        fp[tracer.FP_TAN] = c.tan_half
        fp[studio.FP_PIX] = 2.0 * c.tan_half / self.height  # one pixel's angle: the checker's filter
        tracer.bake_background(self.bg, self.bg8, self.env, self.shadow, fp, self.width, self.height)
        self._cam_args = tuple(v.astype(np.float32) for v in (c.eye, c.fwd, c.right, c.up))

    def _screen_rect(self, corners: np.ndarray) -> tuple[int, int, int, int] | None:
        """Pixel rectangle (x0, y0, x1, y1), end exclusive, covering world points; None if empty."""
        c = self.camera
        v = corners - c.eye
        z = v @ c.fwd
        if (z <= 1e-4).any():  # reaches behind the camera: the whole screen
            return 0, 0, self.width, self.height
        w, h = self.width, self.height
        px = ((v @ c.right) / (z * c.tan_half * w / h) + 1.0) * 0.5 * w
        py = (1.0 - (v @ c.up) / (z * c.tan_half)) * 0.5 * h
        x0 = max(0, int(np.floor(px.min())) - 2)
        x1 = min(w, int(np.ceil(px.max())) + 2)
        y0 = max(0, int(np.floor(py.min())) - 2)
        y1 = min(h, int(np.ceil(py.max())) + 2)
        return (x0, y0, x1, y1) if x0 < x1 and y0 < y1 else None

    def _container_corners(self, cargs) -> np.ndarray | None:
        kind, pos, yaw, radius, height, size = cargs
        if not self.rc.container or kind == tracer.KIND_NONE:
            return None
        if kind == tracer.KIND_GLASS:
            lo = np.array([-radius, 0.0, -radius])
            hi = np.array([radius, height, radius])
        else:
            hi = 0.5 * np.asarray(size)
            lo = -hi
        box = _corners(lo, hi)
        if kind == tracer.KIND_BOX:  # world = R(yaw) local
            cy, sy = np.cos(yaw), np.sin(yaw)
            rot = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
            box = box @ rot.T
        return box + np.asarray(pos)

    def build_volume(self, positions: np.ndarray) -> volume.GridPlan:
        """Density grid, gradient and block classes for these (checked) positions."""
        rc = self.rc
        plan = volume.plan_grid(*bounds(positions), self.spacing, rc.voxel,
                                rc.smoothing, rc.max_grid)
        key = (plan.radius, plan.weights.tobytes())
        if key != self._weights_key:
            w = np.zeros(2 * volume.MAX_RADIUS + 1, np.float32)
            w[: plan.weights.size] = plan.weights
            self.weights.from_numpy(w)
            self._weights_key = key
        dims = plan.dims
        total = dims[0] * dims[1] * dims[2]
        volume.clear_counts(self.counts, total)
        volume.splat(positions, positions.shape[0], self.counts, plan.origin, 1.0 / plan.voxel, dims)
        volume.blur(self.counts, self.tmp_a, self.weights, plan.radius, dims, 2, 1.0)
        volume.blur(self.tmp_a, self.tmp_b, self.weights, plan.radius, dims, 1, 1.0)
        volume.blur(self.tmp_b, self.dens, self.weights, plan.radius, dims, 0, plan.scale)
        volume.gradient(self.dens, self.grad, dims)
        volume.classify_blocks(self.dens, self.cells, dims, plan.cells, rc.iso, volume.CELL)
        volume.blocks_from_cells(self.cells, self.occ, plan.cells, plan.blocks)
        return plan

    def probe(self, x: int, y: int) -> tuple[bool, np.ndarray, np.ndarray]:
        """The last frame's front-surface hit under pixel (x, y): (found, point m, unit normal)."""
        if self._plan is None:
            return False, np.zeros(3), np.zeros(3)
        plan, rc = self._plan, self.rc
        res = ti.ndarray(ti.f32, shape=7)
        tracer.probe(res, x, y, self.dens, self.grad, self.occ, self.width, self.height, *self._cam_args,
                     self.camera.tan_half, plan.origin, plan.voxel, plan.dims, plan.blocks, rc.iso, rc.step,
                     rc.bisection)
        r = res.to_numpy()
        return bool(r[0] > 0.5), r[1:4].astype(np.float64), r[4:7].astype(np.float64)

    def density(self) -> np.ndarray:
        """The last frame's density grid as (nx, ny, nz) (for tests and inspection)."""
        d = self._plan.dims
        return self.dens.to_numpy()[: d[0] * d[1] * d[2]].reshape(d)

    def frame(self, positions, container: dict | None = None, out: np.ndarray | None = None) -> np.ndarray:
        """Render particle positions (N, 3) m and the container; writes into `out` when given."""
        p = check_positions(positions)
        cargs = container_args(container)
        if out is None:
            out = np.empty((self.height, self.width, 3), np.uint8)
        elif out.shape != (self.height, self.width, 3) or out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError(f"out: expected a contiguous ({self.height}, {self.width}, 3) uint8 array")
        t0 = time.perf_counter()
        if self._follow is not None and p.shape[0] > 0:
            lo, hi = bounds(p)
            moved = self._follow.update(0.5 * (lo + hi))
            if moved is not None:
                self.set_camera(moved)
        rects = []
        plan = self._no_fluid
        self._plan = None
        if p.shape[0] > 0:
            plan = self.build_volume(p)
            self._plan = plan
            tiled = self._tile_ranges(plan)
            ti.sync()
            far = plan.origin + (np.array(plan.dims) - 1) * plan.voxel
            rects.append(self._screen_rect(_corners(plan.origin, far)))
        t1 = time.perf_counter()
        cc = self._container_corners(cargs)
        if cc is not None:
            rects.append(self._screen_rect(cc))
        clear = _union([r for r in rects if r is not None])
        self.keep_clear = None if clear is None else ScreenRect(*clear, self.width, self.height)
        if p.shape[0] > 0 and tiled:  # the water can only show in the tiles that hold its surface
            rects[0] = _intersect(rects[0], self._surface_tiles_rect())
        rect = _union([r for r in rects if r is not None])
        shadow_rect = self._shadow_rect(p, cargs) or (0, 0, 0, 0)
        self._ip[tracer.IP_SHADOW_RECT:tracer.IP_SHADOW_RECT + 4] = shadow_rect
        # The kernel writes every pixel (the background outside both rects), on every backend.
        self._trace(out, p.shape[0] > 0, plan, cargs, rect or (0, 0, 0, 0))
        t2 = time.perf_counter()
        self.timings = {"ms_volume": (t1 - t0) * 1e3, "ms_raycast": (t2 - t1) * 1e3}
        return out

    def _tile_ranges(self, plan: volume.GridPlan) -> bool:
        """Per-tile depth ranges of the surface; False when every tile got the full range."""
        c = self.camera
        if self.use_tiles:
            tracer.clear_tiles(self.tmin, self.tmax, self.n_tiles, 0)
            near = tracer.tile_ranges(self.cells, self.tmin, self.tmax, plan.cells, plan.origin, plan.voxel,
                                      self.width, self.height, *self._cam_args[:4], c.tan_half)
            if not near:
                return True
        tracer.clear_tiles(self.tmin, self.tmax, self.n_tiles, 1)
        return False

    def _surface_tiles_rect(self) -> tuple[int, int, int, int] | None:
        """Pixel rectangle of the tiles whose depth range is not empty (None: no such tile)."""
        tw = -(-self.width // tracer.TILE)
        lo = self.tmin.to_numpy().view(np.float32)
        hi = self.tmax.to_numpy().view(np.float32)
        rows, cols = np.nonzero((lo < hi).reshape(-1, tw))
        if rows.size == 0:
            return None
        t = tracer.TILE
        return (int(cols.min()) * t, int(rows.min()) * t, min(self.width, (int(cols.max()) + 1) * t),
                min(self.height, (int(rows.max()) + 1) * t))

    def _shadow_rect(self, p: np.ndarray, cargs) -> tuple[int, int, int, int] | None:
        """Build this frame's contact shadow; the pixels it can darken (None: no shadow)."""
        e = self.rc.environment
        self._ip[tracer.IP_SHADOW_N] = 0
        if not e.has_table:
            return None
        kind, cpos, cyaw, crad, _cheight, csize = cargs
        cont = None
        if kind != tracer.KIND_NONE and abs(cpos[1] - (0.5 * csize[1] if kind == tracer.KIND_BOX else 0.0)
                                            - e.table_height) < 0.01:  # it stands on the table
            cont = ("glass" if kind == tracer.KIND_GLASS else "box", cpos, cyaw, crad, csize)
        sm = shadow.build(p, self.spacing, e.table_height, e.shadow, cont)
        if sm is None:
            return None
        self.shadow.from_numpy(sm.lit)
        self._fp[studio.FP_SHADOW_X] = sm.x0
        self._fp[studio.FP_SHADOW_Z] = sm.z0
        self._fp[studio.FP_SHADOW_INV] = 1.0 / sm.cell
        self._ip[tracer.IP_SHADOW_N] = sm.lit.shape[0]
        return self._screen_rect(sm.corners(e.table_height))

    def _trace(self, out: np.ndarray, has_fluid: bool, plan: volume.GridPlan, cargs, rect) -> None:
        rc = self.rc
        kind, cpos, cyaw, crad, cheight, csize = cargs
        fp, ip = self._fp, self._ip
        fp[tracer.FP_ORIGIN:tracer.FP_ORIGIN + 3] = plan.origin
        fp[tracer.FP_VOXEL] = plan.voxel
        fp[tracer.FP_ISO] = rc.iso
        fp[tracer.FP_STEP] = rc.step
        fp[tracer.FP_ABSORB:tracer.FP_ABSORB + 3] = rc.absorption
        fp[tracer.FP_CPOS:tracer.FP_CPOS + 3] = cpos
        fp[tracer.FP_CYAW] = cyaw
        fp[tracer.FP_CRAD] = crad
        fp[tracer.FP_CHEIGHT] = cheight
        fp[tracer.FP_CSIZE:tracer.FP_CSIZE + 3] = csize
        ip[tracer.IP_W] = self.width
        ip[tracer.IP_H] = self.height
        ip[tracer.IP_FLUID] = int(has_fluid)
        ip[tracer.IP_DIMS:tracer.IP_DIMS + 3] = plan.dims
        ip[tracer.IP_BLOCKS:tracer.IP_BLOCKS + 3] = plan.blocks
        ip[tracer.IP_BISECT] = rc.bisection
        ip[tracer.IP_KIND] = kind
        ip[tracer.IP_RECT:tracer.IP_RECT + 4] = rect
        tracer.trace(out, self.bg, self.bg8, self.env, self.shadow, self.dens, self.grad, self.occ, self.tmin,
                     self.tmax, fp, ip, rc.refraction == "two_surface", rc.absorbs, rc.container)
        ti.sync()


def _intersect(a, b):
    """Overlap of two (x0, y0, x1, y1) rectangles, None when either is None or they miss."""
    if a is None or b is None:
        return None
    r = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return r if r[0] < r[2] and r[1] < r[3] else None


def _union(rects: list) -> tuple[int, int, int, int] | None:
    if not rects:
        return None
    return (min(r[0] for r in rects), min(r[1] for r in rects), max(r[2] for r in rects),
            max(r[3] for r in rects))


def _corners(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                     for i in (0, 1) for j in (0, 1) for k in (0, 1)])
