"""The particles every unit shares: positions, velocities, densities, pressures, accelerations,
the neighbour grid, the mass and the kernel constants (computed once per scene).

Each step reorders the particles by grid cell (x, v, ids and the persistent fields that units
register, e.g. a solver's warm-start values), collects the neighbour lists and sums the density,
the container's share included.
"""

import taichi as ti

from sim import backend
from sim.config import PhysicsConfig
from sim.grid import NeighbourGrid
from sim.kernels import Coefficients, lattice_density_sum, lattice_gradient_factor, poly6, spiky_grad

vec3 = ti.math.vec3
# On the CPU a parallel loop costs ~60 us to start (two cores), more than the O(N) work of the
# light loops (bounding box, counting, reordering, reductions): those run on one thread; the
# neighbour loops too for fluids up to this size.
SERIAL_MAX_PARTICLES = 1000


@ti.data_oriented
class Particles:
    def __init__(self, cfg: PhysicsConfig, capacity: int, walls):
        self.walls = walls
        cap = max(1, capacity)
        self.capacity = cap
        h = cfg.h
        co = Coefficients(h)
        self.h = h
        self.h2 = h * h
        self.spacing = cfg.spacing
        self.rho0 = cfg.rest_density
        self.mass = cfg.rest_density / lattice_density_sum(cfg.spacing, h)
        self.c_poly6 = co.poly6
        # lattice-corrected spiky gradient: exact for a linear field on a resting lattice
        self.c_spiky = co.spiky_grad / lattice_gradient_factor(cfg.spacing, h)
        self.self_density = self.mass * co.poly6 * h**6
        self.gravity = vec3(*cfg.gravity)
        self.world_lo = vec3(*cfg.world_min)
        self.world_hi = vec3(*cfg.world_max)

        self.x = ti.Vector.field(3, ti.f32, shape=cap)
        self.v = ti.Vector.field(3, ti.f32, shape=cap)
        self.acc = ti.Vector.field(3, ti.f32, shape=cap)
        self.ids = ti.field(ti.i32, shape=cap)
        self.rho = ti.field(ti.f32, shape=cap)
        self.p = ti.field(ti.f32, shape=cap)
        self.tmp3 = ti.Vector.field(3, ti.f32, shape=cap)
        self.tmp = ti.field(ti.f32, shape=cap)
        self.tmpi = ti.field(ti.i32, shape=cap)
        self.persistent: list = []  # scalar fields that follow the particles through the reorder

        cpu = not backend.is_gpu()
        self.serial_light = cpu
        self.serial_heavy = cpu and cap <= SERIAL_MAX_PARTICLES
        self.grid = NeighbourGrid(cap, cfg.world_min, cfg.world_max, h, cfg.max_neighbours,
                                  cfg.deterministic, parallel_device=backend.is_gpu(), serial=cpu)

    def keep(self, field) -> None:
        """Register a per-particle scalar field that must follow the particles' reorder."""
        self.persistent.append(field)

    # --- kernels shared by the units --------------------------------------------------------------

    @ti.func
    def w(self, d) -> ti.f32:
        return poly6(d.dot(d), self.h2, self.c_poly6)

    @ti.func
    def grad_w(self, d):
        return spiky_grad(d, d.dot(d), self.h, self.c_spiky)

    @ti.func
    def wall_density(self, xi) -> ti.f32:
        """The container's share of the summed density at xi, rho0 S(x)."""
        r = 0.0
        if ti.static(self.walls.active):
            r = self.rho0 * self.walls.share(xi)
        return r

    # --- passes -----------------------------------------------------------------------------------

    @ti.func
    def sort(self, n, serial: ti.template(), cell_sort: ti.template()):
        self.grid.sort_pass(self.x, n, serial, cell_sort)
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            k = self.grid.slot[i]
            self.tmp3[k] = self.x[i]
            self.tmpi[k] = self.ids[i]
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            self.x[i] = self.tmp3[i]
            self.ids[i] = self.tmpi[i]
        self._permute_vec(self.v, n)
        for f in ti.static(self.persistent):
            self._permute(f, n)

    @ti.func
    def _permute_vec(self, f: ti.template(), n):
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            self.tmp3[self.grid.slot[i]] = f[i]
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            f[i] = self.tmp3[i]

    @ti.func
    def _permute(self, f: ti.template(), n):
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            self.tmp[self.grid.slot[i]] = f[i]
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            f[i] = self.tmp[i]

    @ti.func
    def density(self, n, dt):
        """Neighbour lists, then rho_i = sum_j m W_ij (self term included, so an isolated particle
        keeps a density) plus the container's share rho0 S(x_i)."""
        self.grid.overflow[None] = 0
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            self.grid.collect(i, self.x)
            xi = self.x[i]
            r = self.self_density
            for k in range(self.grid.nnbr[i]):
                r += self.mass * self.w(xi - self.x[self.grid.nbr[i, k]])
            self.rho[i] = r + self.wall_density(xi)
