"""One SPH time step in Taichi (paper section 3.3): grid -> density -> pressure -> viscosity ->
surface tension -> integrate -> container collision.

Terms a scene leaves out (viscosity, surface tension, XSPH, walls, external force) are removed
at compile time with `ti.static`; physical constants are compile-time constants of the instance.
"""



import numpy as np
import taichi as ti

from sim import backend, pressure, surface_tension, viscosity, walls, xsph
from sim.config import PhysicsConfig
from sim.grid import NeighbourGrid
from sim.kernels import (
    Coefficients,
    half_lattice_density_sum,
    lattice_density_sum,
    lattice_gradient_factor,
    poly6,
    poly6_grad,
    poly6_lap,
    spiky_grad,
    visc_lap,
)

vec3 = ti.math.vec3
REDUCE_BLOCK = 256
SERIAL_MAX_PARTICLES = 1000


@ti.data_oriented
class Solver:
    def __init__(self, cfg: PhysicsConfig, capacity: int):
        self.cfg = cfg
        cap = max(1, capacity)
        self.capacity = cap
        h = cfg.h
        co = Coefficients(h)
        self.h = h
        self.h2 = h * h
        self.c_poly6 = co.poly6
        self.c_poly6_grad = co.poly6_grad
        self.c_poly6_lap = co.poly6_lap
        self.c_spiky = co.spiky_grad / lattice_gradient_factor(cfg.spacing, h)
        self.c_visc = co.visc_lap
        self.rho0 = cfg.rest_density
        self.mass = cfg.rest_density / lattice_density_sum(cfg.spacing, h)
        self.self_density = self.mass * self.c_poly6 * h**6
        # Wall share, scaled so the first layer of a resting lattice (half a spacing from the wall)
        # has the rest density.
        missing = 1.0 - self.mass * half_lattice_density_sum(cfg.spacing, h) / cfg.rest_density
        self.wall_scale = max(0.0, missing / walls.wall_density_fraction_np(0.5 * cfg.spacing / h))
        self.wall_margin = 0.05 * cfg.spacing
        self.k = cfg.stiffness
        self.tait_b = cfg.rest_density * cfg.stiffness / cfg.tait_gamma
        self.gamma = cfg.tait_gamma
        self.mu = cfg.viscosity
        self.sigma = cfg.surface_tension
        self.st_threshold = cfg.surface_threshold * cfg.rest_density / h
        self.eps = cfg.xsph
        self.gravity = vec3(*cfg.gravity)
        self.use_visc = cfg.viscosity > 0.0
        self.use_art = cfg.artificial_viscosity > 0.0
        self.alpha_c_hs = cfg.artificial_viscosity * cfg.sound_speed * 0.5 * h
        self.hs2 = 0.25 * h * h
        self.use_st = cfg.surface_tension > 0.0
        self.normal_curvature = cfg.curvature == "normal_divergence"
        self.use_xsph = cfg.xsph > 0.0
        self.use_force = cfg.external_force
        self.accurate = cfg.pressure == "accurate"
        self.tait = cfg.eos == "tait"
        self.clamp = cfg.clamp_negative_pressure
        self.kind = cfg.container.kind
        self.n_surfaces = {"glass": walls.GLASS_SURFACES, "box": walls.BOX_SURFACES, "none": 0}[self.kind]
        self.radius = cfg.container.radius
        self.half = vec3(*(0.5 * s for s in cfg.container.size))
        self.friction = cfg.container.friction
        self.world_lo = vec3(*cfg.world_min)
        self.world_hi = vec3(*cfg.world_max)

        self.x = ti.Vector.field(3, ti.f32, shape=cap)
        self.v = ti.Vector.field(3, ti.f32, shape=cap)
        self.ids = ti.field(ti.i32, shape=cap)
        self.rho = ti.field(ti.f32, shape=cap)
        self.p = ti.field(ti.f32, shape=cap)
        self.tmp3 = ti.Vector.field(3, ti.f32, shape=cap)
        self.tmp3b = ti.Vector.field(3, ti.f32, shape=cap)
        self.tmpi = ti.field(ti.i32, shape=cap)
        if self.use_st:
            self.grad_rho = ti.Vector.field(3, ti.f32, shape=cap)
            self.kappa = ti.field(ti.f32, shape=cap)
            self.kappa_bar = ti.field(ti.f32, shape=cap)
            if self.normal_curvature:
                self.normal = ti.Vector.field(3, ti.f32, shape=cap)
        if self.use_xsph:
            self.v_new = ti.Vector.field(3, ti.f32, shape=cap)
        # container pose at the start and the end of the substep, and the control inputs
        self.c_pos = ti.Vector.field(3, ti.f32, shape=2)
        self.c_yaw = ti.field(ti.f32, shape=2)
        self.c_rot = ti.Vector.field(2, ti.f32, shape=2)  # cos, sin of the yaw
        self.c_vel = ti.Vector.field(3, ti.f32, shape=())
        self.c_omega = ti.field(ti.f32, shape=())
        self.force = ti.Vector.field(3, ti.f32, shape=())
        self.radial = ti.Vector.field(3, ti.f32, shape=())
        self.radial_ks = ti.field(ti.f32, shape=2)  # strength, radius
        # reductions: max |v|^2, max |a|^2, max rho, sum of compression, non-finite count, outside count
        self.red = ti.Vector.field(5, ti.f32, shape=())
        blocks = (cap + REDUCE_BLOCK - 1) // REDUCE_BLOCK
        self.red_block = ti.Vector.field(3, ti.f32, shape=blocks)
        self.red_block_i = ti.Vector.field(2, ti.i32, shape=blocks)
        # On the CPU a parallel loop costs ~60 us to start (two cores), more than the O(N) work of
        # the light loops (bounding box, counting, reordering, reductions) for any scene here:
        # those run on one thread; the neighbour loops too for small fluids.
        cpu = not backend.is_gpu()
        self.serial_light = cpu
        self.serial_heavy = cpu and cap <= SERIAL_MAX_PARTICLES
        self.grid = NeighbourGrid(cap, cfg.world_min, cfg.world_max, h, cfg.max_neighbours, cfg.deterministic,
                                  parallel_device=backend.is_gpu(), serial=self.serial_light)

    # --- particle order ------------------------------------------------------------------------

    def sort(self, n: int) -> None:
        """Reorder the particles by cell (the neighbour lists and densities follow in `density`)."""
        self.grid.sort(self.x, n)

    # --- container geometry ---------------------------------------------------------------------

    @ti.func
    def surface(self, k: ti.i32, xw, t: ti.i32):
        """Wall k seen from world point xw with the container pose t (0 start, 1 end of substep):
        (distance inside, inward normal in world frame)."""
        c = self.c_rot[t][0]
        s = self.c_rot[t][1]
        local = walls.rotate_y(xw - self.c_pos[t], c, -s)
        d = 0.0
        nrm = vec3(0.0)
        if ti.static(self.kind == "glass"):
            d, nrm = walls.glass_surface(k, local, self.radius)
        else:
            d, nrm = walls.box_surface(k, local, self.half)
        return d, walls.rotate_y(nrm, c, s)

    @ti.func
    def wall_share(self, dist: ti.f32) -> ti.f32:
        return self.wall_scale * walls.wall_density_fraction(dist / self.h)

    @ti.func
    def fluid_share(self, xw) -> ti.f32:
        """Part of the kernel around xw not cut off by walls. Walls meeting at an edge or a corner
        overlap behind it; the product of the single-wall shares counts that overlap once."""
        share = 1.0
        for s in range(self.n_surfaces):
            dist, _nrm = self.surface(s, xw, 0)
            if dist < self.h:
                share *= 1.0 - self.wall_share(dist)
        return share

    @ti.func
    def wall_velocity(self, xw):
        r = xw - self.c_pos[1]
        w = self.c_omega[None]
        return self.c_vel[None] + vec3(w * r[2], 0.0, -w * r[0])

    # --- passes ---------------------------------------------------------------------------------

    @ti.func
    def _density(self, n):
        """Apply the grid's order, find neighbours, then density and pressure (EOS)."""
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            k = self.grid.slot[i]
            self.tmp3[k] = self.x[i]
            self.tmp3b[k] = self.v[i]
            self.tmpi[k] = self.ids[i]
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            self.x[i] = self.tmp3[i]
            self.v[i] = self.tmp3b[i]
            self.ids[i] = self.tmpi[i]
        self.grid.overflow[None] = 0
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            self.grid.collect(i, self.x)
            xi = self.x[i]
            r = self.self_density
            for k in range(self.grid.nnbr[i]):
                d = xi - self.x[self.grid.nbr[i, k]]
                r += self.mass * poly6(d.dot(d), self.h2, self.c_poly6)
            if ti.static(self.n_surfaces > 0):
                r += self.rho0 * (1.0 - self.fluid_share(xi))
            self.rho[i] = r
            p = 0.0
            if ti.static(self.tait):
                p = pressure.eos_tait(r, self.rho0, self.tait_b, self.gamma)
            else:
                p = pressure.eos_linear(r, self.rho0, self.k)
            if ti.static(self.clamp):
                p = ti.max(p, 0.0)
            self.p[i] = p

    @ti.func
    def _curvature(self, n):
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            xi = self.x[i]
            g = vec3(0.0)
            lap = self.mass * poly6_lap(0.0, self.h2, self.c_poly6_lap)
            for k in range(self.grid.nnbr[i]):
                d = xi - self.x[self.grid.nbr[i, k]]
                r2 = d.dot(d)
                g += self.mass * poly6_grad(d, r2, self.h2, self.c_poly6_grad)
                lap += self.mass * poly6_lap(r2, self.h2, self.c_poly6_lap)
            self.grad_rho[i] = g
            if ti.static(self.normal_curvature):
                self.normal[i] = surface_tension.unit_normal(g, self.st_threshold)
            else:
                self.kappa[i] = surface_tension.curvature(lap, g, self.st_threshold)
        if ti.static(self.normal_curvature):
            for i in range(n):
                xi = self.x[i]
                ni = self.normal[i]
                num = 0.0
                den = 0.0
                if ni.dot(ni) > 0.0:
                    for k in range(self.grid.nnbr[i]):
                        j = self.grid.nbr[i, k]
                        nj = self.normal[j]
                        if nj.dot(nj) > 0.0:
                            d = xi - self.x[j]
                            gw = poly6_grad(d, d.dot(d), self.h2, self.c_poly6_grad)
                            vj = self.mass / self.rho[j]
                            num += vj * (nj - ni).dot(gw)
                            den += vj * gw.norm() * d.norm()
                self.kappa[i] = surface_tension.sheet_divergence_curvature(num, den)
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            xi = self.x[i]
            ki = self.kappa[i]
            kb = surface_tension.smooth_pair(self.mass, ki, ki, self.rho[i], self.self_density / self.mass)
            for k in range(self.grid.nnbr[i]):
                j = self.grid.nbr[i, k]
                d = xi - self.x[j]
                kb += surface_tension.smooth_pair(self.mass, ki, self.kappa[j], self.rho[j],
                                                  poly6(d.dot(d), self.h2, self.c_poly6))
            self.kappa_bar[i] = kb

    @ti.func
    def _forces(self, n, dt):
        """Accelerations; updates velocities (symplectic Euler)."""
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            xi = self.x[i]
            vi = self.v[i]
            rhoi = self.rho[i]
            pi = self.p[i]
            a = self.gravity
            for k in range(self.grid.nnbr[i]):
                j = self.grid.nbr[i, k]
                d = xi - self.x[j]
                r2 = d.dot(d)
                gw = spiky_grad(d, r2, self.h, self.c_spiky)
                if ti.static(self.accurate):
                    a += pressure.accurate_pair(self.mass, pi, rhoi, self.p[j], self.rho[j], gw)
                else:
                    a += pressure.general_pair(self.mass, pi, rhoi, self.p[j], self.rho[j], gw)
                if ti.static(self.use_art):
                    a += viscosity.artificial_pair(self.alpha_c_hs, self.hs2, self.mass, vi, self.v[j], rhoi,
                                                   self.rho[j], d, r2, gw)
                if ti.static(self.use_visc):
                    a += viscosity.pair(self.mu, self.mass, vi, self.v[j], rhoi, self.rho[j],
                                        visc_lap(r2, self.h, self.c_visc))
            if ti.static(self.n_surfaces > 0):
                share = self.fluid_share(xi)
                for s in range(self.n_surfaces):
                    dist, nrm = self.surface(s, xi, 0)
                    if dist < self.h:
                        # the other walls' part of the kernel is not fluid either
                        others = share / (1.0 - self.wall_share(dist))
                        gm = others * self.wall_scale * walls.wall_gradient(dist / self.h, self.h)
                        if ti.static(self.accurate):
                            a += pressure.accurate_wall(pi, rhoi, self.rho0, gm, nrm)
                        else:
                            a += pressure.general_wall(pi, rhoi, self.rho0, gm, nrm)
            if ti.static(self.use_st):
                a += surface_tension.acceleration(self.sigma, self.kappa_bar[i], self.grad_rho[i], rhoi,
                                                  self.rho0, self.st_threshold)
            if ti.static(self.use_force):
                a += self.force[None]
                rr = xi - self.radial[None]
                rl = rr.norm()
                rad = self.radial_ks[1]
                if rad > 0.0 and rl < rad and rl > 1e-9:
                    a += self.radial_ks[0] * (1.0 - rl / rad) / rl * rr
            self.tmp3[i] = a  # applied by _xsph / _integrate: neighbours still read v here

    @ti.func
    def _xsph(self, n, dt):
        """XSPH on the velocities after this step's forces (v + dt a), into v_new."""
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            xi = self.x[i]
            vi = self.v[i] + dt * self.tmp3[i]
            rhoi = self.rho[i]
            dv = vec3(0.0)
            for k in range(self.grid.nnbr[i]):
                j = self.grid.nbr[i, k]
                d = xi - self.x[j]
                vj = self.v[j] + dt * self.tmp3[j]
                dv += xsph.pair(self.mass, vi, vj, rhoi, self.rho[j], poly6(d.dot(d), self.h2, self.c_poly6))
            self.v_new[i] = vi + self.eps * dv

    @ti.func
    def _integrate(self, n, dt):
        """Positions, then collision with the container (at its end-of-substep pose) and the world;
        then the reductions read back by the host."""
        ti.loop_config(serialize=self.serial_heavy)
        for i in range(n):
            v = vec3(0.0)
            if ti.static(self.use_xsph):
                v = self.v_new[i]
            else:
                v = self.v[i] + dt * self.tmp3[i]
            x = self.x[i] + dt * v
            # A margin of its own for each particle (from its id): particles pushed back into
            # the same corner must not land on one point, where SPH cannot part them again.
            spread = ti.math.fract(ti.cast(self.ids[i], ti.f32) * 0.6180339887)
            margin = self.wall_margin * (1.0 + 0.2 * spread)
            if ti.static(self.n_surfaces > 0):
                for s in range(self.n_surfaces):
                    dist, nrm = self.surface(s, x, 1)
                    if dist < margin:
                        x += (margin - dist) * nrm
                        v = self.collide(v, self.wall_velocity(x), nrm)
            for axis in ti.static(range(3)):
                lo = self.world_lo[axis] + margin
                hi = self.world_hi[axis] - margin
                if x[axis] < lo:
                    x[axis] = lo
                    v[axis] = ti.max(v[axis], 0.0)
                elif x[axis] > hi:
                    x[axis] = hi
                    v[axis] = ti.min(v[axis], 0.0)
            self.x[i] = x
            self.v[i] = v
        # Reductions for the time step and the failure checks: max speed, max acceleration,
        # max density, counts of non-finite and escaped particles. Blocks reduce in parallel,
        # then one serial pass over the blocks (contended float atomics cost a density pass).
        nb = (n + REDUCE_BLOCK - 1) // REDUCE_BLOCK
        ti.loop_config(serialize=self.serial_light)
        for b in range(nb):
            v2max = 0.0
            a2max = 0.0
            rmax = 0.0
            bad = 0
            out = 0
            for i in range(b * REDUCE_BLOCK, ti.min(n, (b + 1) * REDUCE_BLOCK)):
                v = self.v[i]
                a = self.tmp3[i]
                x = self.x[i]
                v2 = v.dot(v)
                a2 = a.dot(a)
                if v2 == v2 and v2 < 1e30 and a2 == a2 and x.dot(x) == x.dot(x):
                    v2max = ti.max(v2max, v2)
                    a2max = ti.max(a2max, a2)
                    rmax = ti.max(rmax, self.rho[i])
                else:
                    bad += 1
                outside = 0
                for axis in ti.static(range(3)):
                    if x[axis] < self.world_lo[axis] or x[axis] > self.world_hi[axis]:
                        outside = 1
                if ti.static(self.n_surfaces > 0):
                    for s in range(self.n_surfaces):
                        dist, _nrm = self.surface(s, x, 1)
                        if dist < -0.5 * self.h:
                            outside = 1
                out += outside
            self.red_block[b] = ti.math.vec3(v2max, a2max, rmax)
            self.red_block_i[b] = ti.math.ivec2(bad, out)
        ti.loop_config(serialize=True)
        for _ in range(1):
            m = ti.math.vec3(0.0)
            c = ti.math.ivec2(0)
            for b in range(nb):
                m = ti.max(m, self.red_block[b])
                c += self.red_block_i[b]
            self.red[None] = ti.Vector([m[0], m[1], m[2], ti.cast(c[0], ti.f32), ti.cast(c[1], ti.f32)])

    @ti.func
    def collide(self, v, vw, nrm):
        rel = v - vw
        vn = rel.dot(nrm)
        if vn < 0.0:
            rel -= vn * nrm
            vn = 0.0
        tang = rel - vn * nrm
        return vw + vn * nrm + (1.0 - self.friction) * tang

    # --- host side ------------------------------------------------------------------------------

    @ti.func
    def _pose(self, x0, y0, z0, yaw0, x1, y1, z1, yaw1, dt):
        self.c_pos[0] = vec3(x0, y0, z0)
        self.c_pos[1] = vec3(x1, y1, z1)
        self.c_yaw[0] = yaw0
        self.c_yaw[1] = yaw1
        self.c_rot[0] = ti.math.vec2(ti.cos(yaw0), ti.sin(yaw0))
        self.c_rot[1] = ti.math.vec2(ti.cos(yaw1), ti.sin(yaw1))
        self.c_vel[None] = vec3(0.0)
        self.c_omega[None] = 0.0
        if dt > 0.0:
            self.c_vel[None] = (self.c_pos[1] - self.c_pos[0]) / dt
            self.c_omega[None] = (yaw1 - yaw0) / dt

    # --- kernels: one per pass (timed phases), or the whole substep in one launch -----------------

    @ti.kernel
    def set_pose(self, x0: ti.f32, y0: ti.f32, z0: ti.f32, yaw0: ti.f32, x1: ti.f32, y1: ti.f32,
                 z1: ti.f32, yaw1: ti.f32, dt: ti.f32):
        self._pose(x0, y0, z0, yaw0, x1, y1, z1, yaw1, dt)

    @ti.kernel
    def density(self, n: ti.i32):
        self._density(n)

    @ti.kernel
    def curvature(self, n: ti.i32):
        self._curvature(n)

    @ti.kernel
    def forces(self, n: ti.i32, dt: ti.f32):
        self._forces(n, dt)

    @ti.kernel
    def smooth_velocity(self, n: ti.i32, dt: ti.f32):
        self._xsph(n, dt)

    @ti.kernel
    def integrate(self, n: ti.i32, dt: ti.f32):
        self._integrate(n, dt)

    @ti.kernel
    def _substep(self, n: ti.i32, dt: ti.f32, x0: ti.f32, y0: ti.f32, z0: ti.f32, yaw0: ti.f32, x1: ti.f32,
                 y1: ti.f32, z1: ti.f32, yaw1: ti.f32, serial: ti.template(), cell_sort: ti.template()):
        # Each pass's loops stay top-level (parallel, with a barrier between them); one launch
        # saves the per-kernel start-up that dominates small scenes.
        self._pose(x0, y0, z0, yaw0, x1, y1, z1, yaw1, dt)
        self.grid.sort_pass(self.x, n, serial, cell_sort)
        self._density(n)
        if ti.static(self.use_st):
            self._curvature(n)
        self._forces(n, dt)
        if ti.static(self.use_xsph):
            self._xsph(n, dt)
        self._integrate(n, dt)

    def substep(self, n: int, dt: float, pose0, yaw0: float, pose1, yaw1: float) -> None:
        self._substep(n, dt, *pose0, yaw0, *pose1, yaw1, *self.grid.mode())

    def set_container(self, pos0, yaw0: float, pos1, yaw1: float, dt: float) -> None:
        self.set_pose(*pos0, yaw0, *pos1, yaw1, dt)

    def set_force(self, force, center, strength: float, radius: float) -> None:
        self.force[None] = list(force)
        self.radial[None] = list(center) if center is not None else [0.0, 0.0, 0.0]
        self.radial_ks[0] = float(strength) if center is not None else 0.0
        self.radial_ks[1] = float(radius) if center is not None else 0.0

    def load(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        n = len(positions)
        x = np.zeros((self.capacity, 3), np.float32)
        v = np.zeros((self.capacity, 3), np.float32)
        x[:n] = positions
        v[:n] = velocities
        self.x.from_numpy(x)
        self.v.from_numpy(v)
        self.ids.from_numpy(np.arange(self.capacity, dtype=np.int32))
        self.tmp3.from_numpy(np.zeros((self.capacity, 3), np.float32))
