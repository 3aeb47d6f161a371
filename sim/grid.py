"""Uniform-grid neighbour search (paper 3.3, after the CUDA "particles" sample).

Cells have half the support radius h as edge and cover only the box around the particles (found
each step), so the cells to clear and scan grow with the fluid, not with the world. Each step: a
cell id per particle, atomic counts,
a prefix sum, a scatter that gives each particle its slot, and the particle arrays are reordered
by cell. Cell ids run x fastest, so the cells of one row that meet [x - h, x + h] hold one
contiguous run of sorted particles; rows whose y-z distance from the particle is h or more are
skipped. That tests about 3 candidates per neighbour, against 6.4 for the 27 cells of edge h. The
scan writes neighbour lists, which the later passes reuse.

Deterministic mode keeps the particles of a cell in their previous order, so every float sum is
the same on every run: on the CPU by a serial scatter (microseconds), on a GPU by an atomic
scatter followed by a per-cell sort of the few particles of each cell. Without it the scatter is
atomic and the order inside a cell varies from run to run.
"""


import math

import taichi as ti

BLOCK = 256


@ti.data_oriented
class NeighbourGrid:
    def __init__(self, capacity: int, world_min, world_max, h: float, max_neighbours: int,
                 deterministic: bool, parallel_device: bool = False, serial: bool = False):
        self.h = float(h)
        self.cell_size = 0.5 * self.h
        world_res = [max(1, math.ceil((b - a) / self.cell_size)) + 2 for a, b in zip(world_min, world_max,
                                                                                strict=True)]
        self.max_cells = world_res[0] * world_res[1] * world_res[2]
        self.max_nb = int(max_neighbours)
        self.deterministic = bool(deterministic)
        self.parallel_device = bool(parallel_device)
        self.serial = bool(serial)  # run every loop on one thread (small fluids on a CPU)
        self.blocks = (capacity + BLOCK - 1) // BLOCK
        self.owner = ti.field(ti.i32, shape=capacity)  # slot -> particle (GPU deterministic mode)
        self.cell = ti.field(ti.i32, shape=capacity)
        self.slot = ti.field(ti.i32, shape=capacity)
        self.count = ti.field(ti.i32, shape=self.max_cells)
        self.start = ti.field(ti.i32, shape=self.max_cells + 1)
        self.fill = ti.field(ti.i32, shape=self.max_cells)
        self.nbr = ti.field(ti.i32, shape=(capacity, self.max_nb))
        self.nnbr = ti.field(ti.i32, shape=capacity)
        self.overflow = ti.field(ti.i32, shape=())
        self.origin = ti.Vector.field(3, ti.f32, shape=())
        self.dims = ti.Vector.field(3, ti.i32, shape=())
        self.num_cells = ti.field(ti.i32, shape=())
        self.block_lo = ti.Vector.field(3, ti.f32, shape=self.blocks)
        self.block_hi = ti.Vector.field(3, ti.f32, shape=self.blocks)
        self.block_sum = ti.field(ti.i32, shape=(self.max_cells + BLOCK - 1) // BLOCK)

    @ti.func
    def cell_coord(self, p):
        c = ti.cast(ti.floor((p - self.origin[None]) / self.cell_size), ti.i32)
        return ti.math.clamp(c, 0, self.dims[None] - 1)

    @ti.func
    def cell_index(self, c):
        d = self.dims[None]
        return (c[2] * d[1] + c[1]) * d[0] + c[0]

    @ti.func
    def count_and_scan(self, x, n, serial: ti.template()):
        # the particles' bounding box, in blocks, then one serial pass over the blocks
        ti.loop_config(serialize=self.serial)
        for b in range(self.blocks):
            lo = ti.math.vec3(1e30)
            hi = ti.math.vec3(-1e30)
            for i in range(b * BLOCK, ti.min(n, (b + 1) * BLOCK)):
                lo = ti.min(lo, x[i])
                hi = ti.max(hi, x[i])
            self.block_lo[b] = lo
            self.block_hi[b] = hi
        ti.loop_config(serialize=True)
        for _ in range(1):
            lo = ti.math.vec3(1e30)
            hi = ti.math.vec3(-1e30)
            for b in range((n + BLOCK - 1) // BLOCK):
                lo = ti.min(lo, self.block_lo[b])
                hi = ti.max(hi, self.block_hi[b])
            if n == 0:
                lo = ti.math.vec3(0.0)
                hi = ti.math.vec3(0.0)
            dims = ti.cast(ti.floor((hi - lo) / self.cell_size), ti.i32) + 1
            self.origin[None] = lo
            self.dims[None] = dims
            self.num_cells[None] = dims[0] * dims[1] * dims[2]
        ti.loop_config(serialize=self.serial)
        for i in range(n):  # counts are zero here: the scan below clears what it read
            ci = self.cell_index(self.cell_coord(x[i]))
            self.cell[i] = ci
            ti.atomic_add(self.count[ci], 1)
        if ti.static(serial):
            # On the CPU a serial scan of a few thousand cells costs microseconds (Taichi's
            # parallel prefix sum does not run there); the serial scatter shares its task.
            ti.loop_config(serialize=True)
            for _ in range(1):
                total = 0
                for c in range(self.num_cells[None]):
                    self.start[c] = total
                    self.fill[c] = 0
                    total += self.count[c]
                    self.count[c] = 0
                self.start[self.num_cells[None]] = total
                for i in range(n):
                    c = self.cell[i]
                    self.slot[i] = self.start[c] + self.fill[c]
                    self.fill[c] += 1
        else:
            self.blocked_scan()

    @ti.func
    def blocked_scan(self):
        """Exclusive prefix sum of the counts in three parallel-friendly passes (for GPUs, where
        one thread walking every cell would cost milliseconds): sums inside blocks of cells, a
        serial pass over the block totals, then each block's offset added."""
        m = self.num_cells[None]
        nb = (m + BLOCK - 1) // BLOCK
        for b in range(nb):
            total = 0
            for c in range(b * BLOCK, ti.min(m, (b + 1) * BLOCK)):
                self.start[c] = total
                total += self.count[c]
            self.block_sum[b] = total
        ti.loop_config(serialize=True)
        for _ in range(1):
            off = 0
            for b in range(nb):
                t = self.block_sum[b]
                self.block_sum[b] = off
                off += t
            self.start[m] = off
        for c in range(m):
            self.start[c] += self.block_sum[c // BLOCK]
            self.fill[c] = 0
            self.count[c] = 0

    @ti.func
    def scatter_atomic(self, n):
        ti.loop_config(serialize=self.serial)
        for i in range(n):
            c = self.cell[i]
            self.slot[i] = self.start[c] + ti.atomic_add(self.fill[c], 1)

    @ti.func
    def sort_cells(self, n):
        """Within each cell, particles in their previous order (deterministic on a GPU)."""
        ti.loop_config(serialize=self.serial)
        for i in range(n):
            self.owner[self.slot[i]] = i
        ti.loop_config(serialize=self.serial)
        for c in range(self.num_cells[None]):
            lo = self.start[c]
            hi = self.start[c + 1]
            for a in range(lo + 1, hi):  # insertion sort: a cell holds a handful of particles
                key = self.owner[a]
                b = a - 1
                while b >= lo and self.owner[b] > key:
                    self.owner[b + 1] = self.owner[b]
                    b -= 1
                self.owner[b + 1] = key
        ti.loop_config(serialize=self.serial)
        for k in range(n):
            self.slot[self.owner[k]] = k

    @ti.func
    def sort_pass(self, x, n, serial: ti.template(), cell_sort: ti.template()):
        """Give each particle its slot in cell order (self.slot); the owner of the particle
        arrays applies it, then calls `collect` per particle."""
        self.count_and_scan(x, n, serial)
        if ti.static(not serial):
            self.scatter_atomic(n)
            if ti.static(cell_sort):
                self.sort_cells(n)

    def mode(self) -> tuple[bool, bool]:
        """(serial scatter, per-cell sort) for the current settings."""
        serial = self.deterministic and not self.parallel_device
        return serial, self.deterministic and not serial

    @ti.kernel
    def _sort(self, x: ti.template(), n: ti.i32, serial: ti.template(), cell_sort: ti.template()):
        self.sort_pass(x, n, serial, cell_sort)

    def sort(self, x, n: int) -> None:
        self._sort(x, n, *self.mode())

    @ti.func
    def gap(self, u: ti.f32, c: ti.i32) -> ti.f32:
        """Distance along one axis from coordinate u (relative to the origin) to cell c."""
        a = c * self.cell_size
        return ti.max(0.0, ti.max(a - u, u - (a + self.cell_size)))


    @ti.func
    def collect(self, i: ti.i32, x):
        """Neighbour list (j != i, r < h) of sorted particle i; call from a parallel loop."""
        h2 = self.h * self.h
        xi = x[i]
        lo = self.cell_coord(xi - self.h)
        hi = self.cell_coord(xi + self.h)
        k = 0
        lost = 0
        org = self.origin[None]
        dims = self.dims[None]
        for cz in range(lo[2], hi[2] + 1):
            gz = self.gap(xi[2] - org[2], cz)
            for cy in range(lo[1], hi[1] + 1):
                gy = self.gap(xi[1] - org[1], cy)
                if gy * gy + gz * gz < h2:
                    row = (cz * dims[1] + cy) * dims[0]
                    for j in range(self.start[row + lo[0]], self.start[row + hi[0] + 1]):
                        if j != i:
                            d = xi - x[j]
                            if d.dot(d) < h2:
                                if k < self.max_nb:
                                    self.nbr[i, k] = j
                                    k += 1
                                else:
                                    lost += 1
        self.nnbr[i] = k
        if lost > 0:
            ti.atomic_add(self.overflow[None], lost)
