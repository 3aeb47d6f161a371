"""The two implicit solves of DFSPH (Bender & Koschier 2015, 2017) on the shared particles.

Both solves look for per-particle stiffness values k_i >= 0 (k_i = p_i / rho_i^2, a pressure
over density squared, so the same number serves any dt) whose velocity change, in the symmetric
pair form of the accurate WCSPH pressure,
    dv_i = -dt [ sum_j m (k_i + k_j) grad W_ij + k_i rho0 G_i ],
cancels a residual s_i (kg/m^3):
    density solve     s_i = rho_i + dt (D rho / Dt)_i - rho0    (the predicted density error)
    divergence solve  s_i = dt (D rho / Dt)_i                    (the density change of the step)
with the density change summed over fluid neighbours and the walls,
    (D rho / Dt)_i = sum_j m (v_i - v_j) . grad W_ij + rho0 (v_i - v_wall(x_i)) . G_i,
G_i the walls' part of sum_j V_j grad W_ij (sim/walls.py): a wall moving into the water raises
the density change as a particle moving into it does, so a dragged glass pushes the water
without compressing it. The walls take no reaction (they follow the hand).

One Jacobi step updates every k_i by omega alpha_i s_i / dt^2, where
    alpha_i = 1 / ( |sum_j m grad W_ij + rho0 G_i|^2 + sum_j |m grad W_ij|^2 )
is the inverse of the residual's own dependence on k_i (the DFSPH factor; Bender & Koschier's
alpha_i / rho_i, the walls' share of sum_j m grad W_ij included, as in SPlisHSPlasH's volume
maps), then projects k_i onto k_i >= 0 (a fluid pulls on nothing: free surfaces stay free).
The relaxation omega is 0.8 where the step raises k_i (s_i > 0: still compressed) and 0.4 where
it lowers it (pushed too far). A single omega of 0.6-1 diverges here (a mode alternating in sign
between neighbours grows: IISPH's Jacobi needs 0.5 for the same reason; SPlisHSPlasH's DFSPH only
ever raises k, which converges at 1 but leaves every overshoot in place, e.g. a lone particle
bounces on the floor). Damping the retreat more than the advance keeps that mode down; against
a single 0.5, at 10k particles, the dam-break block takes 3.3 iterations a substep instead of
4.8 and the dragged glass 11.9 instead of 17.5 (a settled column 41 a frame instead of 65), at
lower peak density errors. Jacobi leaves the smooth part of the error (a whole layer a little
too dense) for last, shrinking it by a few per cent an iteration; a momentum term (heavy ball)
carries half of each particle's last step into the next, which speeds that part up: the dragged
glass takes 7.7-9.6 iterations a substep instead of 12.0-16.4 at 5k-20k particles, the block
3.1-3.6 instead of 3.2-3.7, at peak density errors within a few tenths of a per cent of
before (2.4-2.6 % against 2.1-3.7 %), and a settled column 28 a frame instead of 41. Only in
the bulk (at least BULK_SHARE of a resting lattice's neighbours) and only while the step keeps
its direction: where one step nearly settles the residual, or the walls' collision clips it,
momentum overshoots (a lone particle on the floor bounced to 2.8 cm).
0.8 of the last step's k warm starts the next (0.9 or the full value overshoot: a settled
column keeps moving, at a third more pressure on the floor).
The warm start's velocity change is summed in the factor pass, which visits the neighbours
anyway, so a solve's start is one residual loop. An iteration is two parallel loops: the kick
(the proposed change of k applied, its velocity change) and the residual, which also proposes
the next change of k (from the particle's own values only) and sums the error in blocks. The
error is the mean (and the peak: a mean alone lets a small scene's floor layer fall while the
bulk is exact) of the complementarity residual over rho0 (|s_i| where k_i > 0, a warm start
that pushes too hard counts; max(s_i, 0) where k_i = 0), returned by the kernel, so an
iteration is one launch and one small read.
"""

import math

import numpy as np
import taichi as ti

vec3 = ti.math.vec3
BLOCK = 256
# the Jacobi relaxation where k rises and where it falls, the warm start's share (see above)
RELAX_UP = 0.8
RELAX_DOWN = 0.4
WARM = 0.8
# the share of the last Jacobi step carried into the next, and where: particles with at least
# this share of a resting lattice's neighbours (see above)
MOMENTUM = 0.5
BULK_SHARE = 0.6


def lattice_neighbours(spacing: float, h: float) -> int:
    """Neighbours (0 < r < h) of a particle inside a resting cubic lattice of the spacing."""
    m = int(h / spacing) + 1
    a = np.arange(-m, m + 1) * spacing
    r2 = a[:, None, None] ** 2 + a[None, :, None] ** 2 + a[None, None, :] ** 2
    return int(((r2 > 0) & (r2 < h * h * (1 - 1e-9))).sum())  # not those at h itself


@ti.data_oriented
class Solve:
    """One of the two solves: its stiffness values (kept through the reorder) and residuals."""

    def __init__(self, particles, warm: float):
        cap = particles.capacity
        self.warm = warm
        self.k = ti.field(ti.f32, shape=cap)  # accumulated stiffness, warm start of the next step
        self.dk = ti.field(ti.f32, shape=cap)  # the next Jacobi step's change of k
        particles.keep(self.k)


@ti.data_oriented
class Projection:
    def __init__(self, particles, walls, motion):
        P = particles
        self.P = P
        self.W = walls
        self.motion = motion
        cap = P.capacity
        self.alpha = ti.field(ti.f32, shape=cap)
        self.wall_g = ti.Vector.field(3, ti.f32, shape=cap)  # rho0 G_i
        self.wall_v = ti.Vector.field(3, ti.f32, shape=cap)  # the wall's velocity at x_i
        # m grad W_ij per neighbour, once a step: each iteration reads it in list order instead
        # of gathering x_j and evaluating the kernel again (two neighbour loops an iteration)
        self.mgw = ti.Vector.field(3, ti.f32, shape=(cap, P.grid.max_nb))
        self.density = Solve(P, WARM)
        self.divergence = Solve(P, WARM)
        # each solve's warm start as an acceleration, summed in the factor pass (which visits the
        # neighbours anyway), so a solve's start needs no neighbour loop of its own
        self.density.warm_a = ti.Vector.field(3, ti.f32, shape=cap)
        self.divergence.warm_a = ti.Vector.field(3, ti.f32, shape=cap)
        self.blocks = (cap + BLOCK - 1) // BLOCK
        self.block_err = ti.Vector.field(2, ti.f32, shape=self.blocks)  # sum, max
        self.err = ti.Vector.field(2, ti.f32, shape=())  # mean, peak (fractions of rho0)
        # below this the factor's denominator means an isolated particle: no pressure on it
        m_grad = P.mass * abs(P.c_spiky) * (0.5 * P.h) ** 2
        self.bulk_neighbours = math.ceil(BULK_SHARE * lattice_neighbours(P.spacing, P.h))
        self.denominator_floor = 1e-4 * m_grad * m_grad

    # --- per step, after the density pass ---------------------------------------------------------

    @ti.func
    def factor(self, n, dt):
        """Neighbour lists, the density (as Particles.density: self term, neighbours, the walls'
        share), the DFSPH factor and the warm starts' accelerations, in one pass."""
        P = self.P
        P.grid.overflow[None] = 0
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            xi = P.x[i]
            r, gsum, g2, an, av = self._neighbours(i)
            kn = self.density.warm * ti.max(self.density.k[i], 0.0)
            kv = self.divergence.warm * ti.max(self.divergence.k[i], 0.0)
            if ti.static(self.W.active):
                r += P.rho0 * self.W.share(xi)
                wg = P.rho0 * self.W.gradient(xi)
                self.wall_g[i] = wg
                self.wall_v[i] = self.W.velocity_at(xi)
                gsum += wg
                an += kn * wg
                av += kv * wg
            self.density.warm_a[i] = an
            self.divergence.warm_a[i] = av
            P.rho[i] = r
            den = gsum.dot(gsum) + g2
            a = 0.0
            if den > self.denominator_floor:
                a = 1.0 / den
            self.alpha[i] = a

    @ti.func
    def _neighbours(self, i):
        """The neighbour list of sorted particle i (as NeighbourGrid.collect), then the sums over
        it: density, sum m grad W, sum |m grad W|^2, both warm starts' sum_j (k_i + k_j) m grad W_ij."""
        P = self.P
        G = P.grid
        dn, dv = self.density, self.divergence
        self._collect(i)
        xi = P.x[i]
        kn = dn.warm * ti.max(dn.k[i], 0.0)  # the warm starts, as _warm will set them
        kv = dv.warm * ti.max(dv.k[i], 0.0)
        r = P.self_density
        gsum, an, av = vec3(0.0), vec3(0.0), vec3(0.0)
        g2 = 0.0
        for k in range(G.nnbr[i]):
            j = G.nbr[i, k]
            d = xi - P.x[j]
            r += P.mass * P.w(d)
            g = P.mass * P.grad_w(d)
            self.mgw[i, k] = g
            gsum += g
            g2 += g.dot(g)
            an += (kn + dn.warm * ti.max(dn.k[j], 0.0)) * g
            av += (kv + dv.warm * ti.max(dv.k[j], 0.0)) * g
        return r, gsum, g2, an, av

    @ti.func
    def _collect(self, i):
        """NeighbourGrid.collect's list, the same neighbours in the same order, with the distance
        test counted instead of branched on: a third of the candidates are neighbours, so the
        branch is mispredicted often (about 10 % faster on the CPU)."""
        P = self.P
        G = P.grid
        h2 = G.h * G.h
        xi = P.x[i]
        lo = G.cell_coord(xi - G.h)
        hi = G.cell_coord(xi + G.h)
        org = G.origin[None]
        dims = G.dims[None]
        k = 0
        for cz in range(lo[2], hi[2] + 1):
            gz = G.gap(xi[2] - org[2], cz)
            for cy in range(lo[1], hi[1] + 1):
                gy = G.gap(xi[1] - org[1], cy)
                if gy * gy + gz * gz < h2:
                    row = (cz * dims[1] + cy) * dims[0]
                    for j in range(G.start[row + lo[0]], G.start[row + hi[0] + 1]):
                        d = xi - P.x[j]
                        if k < G.max_nb:  # almost always: a predictable branch
                            G.nbr[i, k] = j  # kept only if counted below
                        k += ti.select(d.dot(d) < h2 and j != i, 1, 0)
        G.nnbr[i] = ti.min(k, G.max_nb)
        if k > G.max_nb:
            ti.atomic_add(G.overflow[None], k - G.max_nb)

    @ti.func
    def reset(self, n, dt):
        """Fresh particles: no warm start."""
        for i in range(n):
            self.density.k[i] = 0.0
            self.divergence.k[i] = 0.0
            self.P.p[i] = 0.0

    @ti.func
    def publish(self, n, dt):
        """The state's pressure: both solves' stiffness, p = k rho^2."""
        P = self.P
        ti.loop_config(serialize=P.serial_light)
        for i in range(n):
            P.p[i] = (self.density.k[i] + self.divergence.k[i]) * P.rho[i] * P.rho[i]

    # --- the iteration's loops ---------------------------------------------------------------------

    @ti.func
    def _warm(self, sv: ti.template(), n, dt, density: ti.template()):
        """The warm start: k scaled, its velocity change from the factor pass's sum."""
        P = self.P
        # the walls' collision makes it a heavy loop
        ti.loop_config(serialize=ti.static(P.serial_heavy if density and self.W.active else P.serial_light))
        for i in range(n):
            sv.k[i] = sv.warm * ti.max(sv.k[i], 0.0)
            sv.dk[i] = 0.0  # no step before the first: no momentum
            self._move(i, P.v[i] - dt * sv.warm_a[i], dt, density)

    @ti.func
    def _kick(self, sv: ti.template(), n, dt, density: ti.template()):
        """Apply the step the residual loop proposed: k += dk, its velocity change."""
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            ki = sv.dk[i]
            sv.k[i] += ki  # own value only: the neighbours' dk is read, never their k
            a = vec3(0.0)
            for k in range(P.grid.nnbr[i]):
                a += (ki + sv.dk[P.grid.nbr[i, k]]) * self.mgw[i, k]
            if ti.static(self.W.active):
                a += ki * self.wall_g[i]
            self._move(i, P.v[i] - dt * a, dt, density)  # in place: no neighbour's v is read

    @ti.func
    def _move(self, i, v, dt, density: ti.template()):
        P = self.P
        if ti.static(self.W.active and density):
            # the displacement the drift will make, the walls' collision included: a
            # particle that the walls stop must not count as moving into its neighbours
            x0 = P.x[i]
            xc, _vc = self.W.collide(x0 + dt * v, v, self.motion.margin(i))
            v = (xc - x0) / dt
        P.v[i] = v

    @ti.func
    def _residual(self, sv: ti.template(), n, dt, density: ti.template()):
        """The residual, the next Jacobi step's change of k (applied by _kick if the solve goes
        on) and each block's error, in one parallel loop over blocks of particles."""
        P = self.P
        inv_dt2 = 1.0 / (dt * dt)
        nb = (n + BLOCK - 1) // BLOCK
        ti.loop_config(serialize=P.serial_heavy)
        for b in range(nb):
            e = 0.0
            peak = 0.0
            for i in range(b * BLOCK, ti.min(n, (b + 1) * BLOCK)):
                vi = P.v[i]
                d = 0.0
                for k in range(P.grid.nnbr[i]):
                    d += (vi - P.v[P.grid.nbr[i, k]]).dot(self.mgw[i, k])
                if ti.static(self.W.active):
                    d += (vi - self.wall_v[i]).dot(self.wall_g[i])
                s = dt * d
                if ti.static(density):
                    s += P.rho[i] - P.rho0
                ki = sv.k[i]
                ai = self.alpha[i]
                step = ti.select(s > 0.0, RELAX_UP, RELAX_DOWN) * ai * s * inv_dt2
                # momentum: in the bulk, while the step keeps its direction (see above)
                last = sv.dk[i]
                step += ti.select(step * last > 0.0 and P.grid.nnbr[i] >= self.bulk_neighbours,
                                  MOMENTUM * last, 0.0)
                sv.dk[i] = ti.max(ki + step, 0.0) - ki
                # an isolated particle (no factor) has nothing to push on: not an error; one
                # that pushes (k > 0) should sit at the target from both sides, one that does
                # not only from above
                if ai > 0.0:
                    r = ti.select(ki <= 0.0, ti.max(s, 0.0), s)
                    e += ti.abs(r)
                    peak = ti.max(peak, ti.abs(r))
            self.block_err[b] = ti.math.vec2(e, peak)

    @ti.func
    def _error(self, n):
        nb = (n + BLOCK - 1) // BLOCK
        ti.loop_config(serialize=True)
        for _ in range(1):
            e = ti.math.vec2(0.0)
            for b in range(nb):
                e[0] += self.block_err[b][0]
                e[1] = ti.max(e[1], self.block_err[b][1])
            self.err[None] = ti.math.vec2(e[0] / ti.max(n, 1), e[1]) / self.P.rho0

    # --- kernels the host loop launches ------------------------------------------------------------

    @ti.kernel
    def start(self, sv: ti.template(), n: ti.i32, dt: ti.f32, density: ti.template(), tol: ti.f32,
              peak_tol: ti.f32) -> ti.f32:
        """Apply the warm start, then the residual: its error over the tolerances (the mean's
        and the peak's, whichever is larger; converged at <= 1)."""
        self._warm(sv, n, dt, density)
        self._residual(sv, n, dt, density)
        self._error(n)
        return ti.max(self.err[None][0] / tol, self.err[None][1] / peak_tol)

    @ti.kernel
    def iterate(self, sv: ti.template(), n: ti.i32, dt: ti.f32, density: ti.template(), tol: ti.f32,
                peak_tol: ti.f32) -> ti.f32:
        """One Jacobi step: the proposed stiffness change applied, its velocity change, the new
        residual (and the next step's proposal)."""
        self._kick(sv, n, dt, density)
        self._residual(sv, n, dt, density)
        self._error(n)
        return ti.max(self.err[None][0] / tol, self.err[None][1] / peak_tol)
