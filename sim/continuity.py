"""Density from the continuity equation with delta-SPH diffusion (physics.density = "continuity",
physics.density_diffusion), for the WCSPH scheme.

    D rho_i / Dt = sum_j m (v_i - v_j) . grad W_ij  +  rho0 (v_i - v_wall) . G_i
                   + delta h c sum_j 2 (rho_ji - rho^H_ji) (x_j - x_i) . grad_i W_ij / (r_ij^2 + 0.01 h^2) V_j

The first sum is the continuity equation in its SPH form (Monaghan 1992); the second is the same
sum over the container's wall particles (their gradient share G, sim/walls.py).

Away from the walls the first sum is renormalised (physics.continuity_gradient = "renormalised",
the default; Randles & Libersky 1996, "Smoothed particle hydrodynamics: some recent improvements
and applications", CMAME 139): with M_i = sum_j V_j (x_j - x_i) grad W_ij^T and
L_i = sum_j V_j (v_j - v_i) grad W_ij^T, the velocity gradient L_i M_i^-1 is exact for a linear
velocity field also where a free surface cuts the kernel off, and
    D rho_i / Dt = -rho_i tr(L_i M_i^-1) tr(M_i) / 3.
Why: for a linear field the plain sum is about -rho_i tr(L_i) = -rho_i tr(grad v M_i); at a
free surface M_i is not the identity, so a shear or a stretch that keeps the volume (a drop's
l = 2 oscillation, the corners of a cube rounding) reads as a compression there. That spurious
pressure, in phase with the surface's velocity, fed a drop's oscillation: on a settled drop of
R = 6 spacings the l = 2 amplitude grew x1.8 a period with the plain sum, x1.16 renormalised
(Lamb's decay alone: x0.82), so it still grows, from what this does not address. A
volume-keeping linear flow now changes no density. The last factor, M's filled share, counts an
isotropic compression as the plain sum does (a squeeze along a flat surface's normal reads about
0.83 of it here, 0.5 plain): fully renormalised, water thrown against the world's hard bounds read
2.7 rho0. Spray, a line or a sheet of particles (an eigenvalue of M below 0.25; 1 in the bulk,
0.5 on a flat surface, 0.29 at a lattice cube's corner) and particles within the walls' reach
keep the plain sum. Caveat: the symmetric pressure force pairs with the plain sum to keep energy;
at a free surface the renormalised rate breaks that pairing. Measured: a free spinning cube
gains no energy about its centre (tests: -2.4 % over 0.3 s, -3.7 % plain, the diffusion's); but
without the diffusion and with negative pressures unclamped, a free cube blew up after 0.12 s
(0.31 s with the plain sum). The last term is the
density diffusion of Molteni & Colagrossi (2009, "A simple procedure to improve the pressure
evaluation in hydrodynamic context using the SPH", Comput. Phys. Commun. 180), applied to the
density minus its hydrostatic part, rho^H_ji = (rho0 / c^2) g . (x_j - x_i), as Fourtakas et al.
(2019, "Local uniform stencil (LUST) boundary condition ...", Comput. Fluids 190) do, so that it
smooths the particle noise without pulling a resting column's density gradient flat.

Why: a summed density reads low wherever the kernel is cut off by a free surface (about 0.65
rho0 on the outer layer). With surface tension that layer must carry the Laplace pressure, so it
packs itself denser than the bulk (a "skin"); in a column it leaves the top layers at negative,
clamped pressure. The continuity density starts at the rest density there and changes only with
the flow. Initial densities are the summed ones, raised to the rest density where the kernel is
cut off (a fluid at rest is at its rest density); a column standing on the floor starts at its
hydrostatic density (sim/seeding.py seeds it compressed by its weight, so that a resting fluid
does not first sink and ring); a particle with no neighbours keeps the rest
density (or its summed one against a wall), so spray carries no pressure memory.
"""

import numpy as np
import taichi as ti

from sim.config import PhysicsConfig
from sim.kernels import MIN_MOMENT_EIGENVALUE, all_eigenvalues_above


@ti.data_oriented
class ContinuityDensity:
    phase = "density"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        self.W = walls
        self.rho = ti.field(ti.f32, shape=particles.capacity)  # carried from step to step
        particles.keep(self.rho)
        self.delta_hc = cfg.density_diffusion * cfg.h * cfg.sound_speed
        self.hydro = cfg.rest_density / cfg.stiffness  # rho0 / c^2
        self.eps = 0.01 * cfg.h * cfg.h
        self.renormalised = cfg.continuity_gradient == "renormalised"

    def give(self, densities: np.ndarray | None, excess: np.ndarray | None = None) -> None:
        """Densities of the particles being loaded (in their order), or None to start afresh:
        from the summed density, or rho0 + `excess` where that is > 0 (fluid resting on the floor).
        The start values wait in `rho` for `start`; 0 there means the summed density."""
        r = np.zeros(self.P.capacity, np.float32)
        if densities is not None:
            r[: len(densities)] = densities
        elif excess is not None:
            r[: len(excess)] = np.where(excess > 0.0, self.P.rho0 + excess, 0.0)
        self.rho.from_numpy(r)

    @ti.func
    def start(self, n, dt):
        """After a summation pass (Particles.density): the carried density of loaded particles,
        given, or in a column resting on the floor its hydrostatic density (as the summed one,
        but exact at the walls and the surface too), else the summed one (at least the rest
        density: where the kernel is cut off)."""
        P = self.P
        ti.loop_config(serialize=P.serial_light)
        for i in range(n):
            r = self.rho[i]
            if r <= 0.0:
                r = ti.max(P.rho[i], P.rho0)
            self.rho[i] = r
            P.rho[i] = r

    @ti.func
    def update(self, n, dt):
        """Neighbour lists, then rho += dt D rho / Dt into P.rho; copied back in a second loop so
        every particle reads its neighbours' old values."""
        P = self.P
        P.grid.overflow[None] = 0
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            P.grid.collect(i, P.x)
            r = 0.0
            if P.grid.nnbr[i] == 0:
                # a lone particle (spray) is a droplet at rest: the rest density, or more where
                # it is pressed into a wall, as the summed density would have it
                r = ti.max(P.self_density + P.wall_density(P.x[i]), P.rho0)
            else:
                r = self.rho[i] + dt * self.rate(i)
            P.rho[i] = r
        ti.loop_config(serialize=P.serial_light)
        for i in range(n):
            self.rho[i] = P.rho[i]

    @ti.func
    def rate(self, i):
        P = self.P
        xi, vi, ri = P.x[i], P.v[i], self.rho[i]
        div = 0.0
        diff = 0.0
        grad_v = ti.math.mat3(0.0)  # L_i
        moment = ti.math.mat3(0.0)  # M_i
        for k in range(P.grid.nnbr[i]):
            j = P.grid.nbr[i, k]
            d = xi - P.x[j]
            gw = P.grad_w(d)
            div += P.mass * (vi - P.v[j]).dot(gw)
            vol = P.mass / self.rho[j]  # V_j, shared by the renormalisation and the diffusion
            if ti.static(self.renormalised):
                grad_v += vol * (P.v[j] - vi).outer_product(gw)
                moment -= vol * d.outer_product(gw)
            if ti.static(self.delta_hc > 0.0):
                drho = self.rho[j] - ri - self.hydro * P.gravity.dot(-d)
                diff += 2.0 * drho * (-d).dot(gw) / (d.dot(d) + self.eps) * vol
        if ti.static(self.renormalised):
            div = self._renormalised(xi, ri, div, grad_v, moment)
        if ti.static(self.W.active):  # G is 0 beyond the walls' reach
            div += P.rho0 * (vi - self.W.velocity_at(xi)).dot(self.W.gradient(xi))
        return div + self.delta_hc * diff

    @ti.func
    def _renormalised(self, xi, ri, plain, grad_v, moment):
        """-rho tr(L M^-1) tr(M) / 3 where every eigenvalue of M exceeds MIN_MOMENT_EIGENVALUE and no
        wall is in reach, else the plain sum."""
        div = plain
        free = True
        if ti.static(self.W.active):
            free = self.W.near(xi) == 0
        if free and all_eigenvalues_above(moment, MIN_MOMENT_EIGENVALUE):
            div = -ri * (grad_v @ moment.inverse()).trace() * moment.trace() / 3.0
        return div
