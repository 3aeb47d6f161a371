"""Container walls: a rigid glass (open cylinder with a flat floor) or box that the hand moves.

The walls act on the fluid three ways:
- density: a particle within h of a wall gets the solid's share rho0 S(x) of its kernel (tables in
  sim/wall_tables.py: wall particles continuing the resting lattice, so that a lattice at rest is
  at the rest density in every layer, edge and corner; the glass's curvature to first order);
- pressure: mirror wall particles carry the pressure extrapolated from the particle,
  p_b = p_i + rho_i (g - a) . (x_b - x_i) (Adami, Hu & Adams 2012; a: the wall's acceleration
  across it, none along it), so a column at rest carries its weight at rho0 g H down to the
  floor; `pressure_accel` gives that force;
- collision: no particle crosses a wall at its end-of-substep pose, whatever the hand does.
The glass's side wall reaches up to the world's ceiling (it is drawn at its own height); the
world box is a last, hard clamp.
"""

import numpy as np
import taichi as ti

from sim import wall_tables
from sim.config import PhysicsConfig

vec3 = ti.math.vec3
SURFACES = {"glass": 2, "box": 6, "none": 0}


@ti.func
def rotate_y(v, c: ti.f32, s: ti.f32):
    """Rotate v about +y by the angle with cosine c and sine s."""
    return vec3(c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2])


@ti.data_oriented
class Walls:
    def __init__(self, cfg: PhysicsConfig):
        c = cfg.container
        self.kind = c.kind
        self.active = c.kind != "none"
        self.n_surfaces = SURFACES[c.kind]
        self.h = cfg.h
        self.radius = c.radius
        self.half = vec3(*(0.5 * s for s in c.size))
        self.friction = c.friction
        self.margin = 0.05 * cfg.spacing
        self.rho0 = cfg.rest_density
        table = self._table(cfg)
        self.dims = table.shape[:3]
        self.table = ti.field(ti.f32, shape=table.shape)
        self.table.from_numpy(table)
        # pose at the start and the end of the substep; velocity and acceleration of the frame
        self.c_pos = ti.Vector.field(3, ti.f32, shape=2)
        self.c_rot = ti.Vector.field(2, ti.f32, shape=2)  # cos, sin of the yaw
        self.c_vel = ti.Vector.field(3, ti.f32, shape=())
        self.c_omega = ti.field(ti.f32, shape=())
        self.c_acc = ti.Vector.field(3, ti.f32, shape=())

    def _table(self, cfg: PhysicsConfig) -> np.ndarray:
        # WCSPH's walls push back through the pressure their G builds up (continuity) and
        # mirror, so G must keep growing as a particle nears the wall (wall particles at the
        # centroids); DFSPH solves each step for the summed density with G as its first-order
        # prediction, and the centroids' steeper G near the wall overshoots that solve against
        # a moving wall (a glass swept at the kiosk's speed cap: peak 3.0 % against 2.1 %)
        centroids = cfg.solver == "wcsph"
        if self.kind == "glass":
            return wall_tables.glass_table(float(self.radius), float(cfg.h), float(cfg.spacing), centroids)
        if self.kind == "box":
            return wall_tables.box_table(float(cfg.h), float(cfg.spacing), centroids)
        return np.zeros((1, 1, 1, wall_tables.VALUES), np.float32)

    # --- pose -------------------------------------------------------------------------------------

    @ti.func
    def set_pose(self, p0, yaw0: ti.f32, p1, yaw1: ti.f32, dt: ti.f32, acc):
        self.c_pos[0] = p0
        self.c_pos[1] = p1
        self.c_rot[0] = ti.math.vec2(ti.cos(yaw0), ti.sin(yaw0))
        self.c_rot[1] = ti.math.vec2(ti.cos(yaw1), ti.sin(yaw1))
        self.c_vel[None] = vec3(0.0)
        self.c_omega[None] = 0.0
        self.c_acc[None] = acc
        if dt > 0.0:
            self.c_vel[None] = (p1 - p0) / dt
            self.c_omega[None] = (yaw1 - yaw0) / dt

    @ti.func
    def velocity_at(self, xw):
        r = xw - self.c_pos[1]
        w = self.c_omega[None]
        return self.c_vel[None] + vec3(w * r[2], 0.0, -w * r[0])

    # --- analytic surfaces (collision) ------------------------------------------------------------

    @ti.func
    def surface(self, k: ti.i32, xw, t: ti.i32):
        """Wall k seen from world point xw at pose t (0 start, 1 end of substep): (distance
        inside, inward normal in the world frame)."""
        c = self.c_rot[t][0]
        s = self.c_rot[t][1]
        p = rotate_y(xw - self.c_pos[t], c, -s)
        d = 0.0
        nrm = vec3(0.0, 1.0, 0.0)
        if ti.static(self.kind == "glass"):
            if k == 0:
                d = p[1]
            else:
                rxz = ti.sqrt(p[0] * p[0] + p[2] * p[2])
                d = self.radius - rxz
                nrm = vec3(1.0, 0.0, 0.0)
                if rxz > 1e-9:
                    nrm = vec3(-p[0] / rxz, 0.0, -p[2] / rxz)
        else:
            axis = k // 2
            side = 1.0 - 2.0 * (k % 2)  # +1: the wall at -half, -1: the wall at +half
            half = self.half + vec3(0.0)  # a local copy can be indexed at run time
            d = half[axis] + side * p[axis]
            nrm = vec3(0.0)
            nrm[axis] = side
        return d, rotate_y(nrm, c, s)

    @ti.func
    def collide(self, x, v, margin: ti.f32):
        """Push a particle back inside (end-of-substep pose) and remove its velocity into the wall,
        relative to the wall's own; friction takes a fraction of the tangential part."""
        for k in range(self.n_surfaces):
            dist, nrm = self.surface(k, x, 1)
            if dist < margin:
                x += (margin - dist) * nrm
                vw = self.velocity_at(x)
                rel = v - vw
                vn = ti.max(rel.dot(nrm), 0.0)
                tang = rel - rel.dot(nrm) * nrm
                v = vw + vn * nrm + (1.0 - self.friction) * tang
        return x, v

    @ti.func
    def escaped(self, x) -> ti.i32:
        out = 0
        for k in range(self.n_surfaces):
            dist, _nrm = self.surface(k, x, 1)
            if dist < -0.5 * self.h:
                out = 1
        return out

    # --- tabulated share --------------------------------------------------------------------------

    @ti.func
    def _frame(self, xw):
        """Table coordinates (u, v, w in [0, 1]) of world point xw at the start-of-substep pose,
        and the basis B (columns: the table's axes in the world frame)."""
        c = self.c_rot[0][0]
        s = self.c_rot[0][1]
        p = rotate_y(xw - self.c_pos[0], c, -s)
        uvw = vec3(1.0)
        ax = ti.math.mat3(0.0)
        if ti.static(self.kind == "glass"):
            rxz = ti.sqrt(p[0] * p[0] + p[2] * p[2])
            er = vec3(1.0, 0.0, 0.0)
            if rxz > 1e-9:
                er = vec3(p[0] / rxz, 0.0, p[2] / rxz)
            uvw = vec3((self.radius - rxz) / self.h, p[1] / self.h, 0.0)
            ey = vec3(0.0, 1.0, 0.0)
            ax = ti.Matrix.cols([rotate_y(er, c, s), ey, rotate_y(er.cross(ey), c, s)])
        else:
            cols = ti.math.mat3(0.0)
            for a in ti.static(range(3)):
                lo = self.half[a] + p[a]  # distance to the wall at -half
                hi = self.half[a] - p[a]
                sign = 1.0
                if hi < lo:
                    sign = -1.0
                uvw[a] = ti.min(lo, hi) / self.h
                e = vec3(0.0)
                e[a] = sign
                e = rotate_y(e, c, s)
                for r in ti.static(range(3)):
                    cols[r, a] = e[r]
            ax = cols
        return ti.math.clamp(uvw, 0.0, 1.0), ax

    @ti.func
    def _lookup(self, uvw, k: ti.i32) -> ti.f32:
        """Tri-linear interpolation of table value k."""
        f = vec3(uvw[0] * (self.dims[0] - 1), uvw[1] * (self.dims[1] - 1), uvw[2] * (self.dims[2] - 1))
        i0 = ti.min(ti.cast(ti.floor(f), ti.i32), ti.Vector([self.dims[0] - 2, self.dims[1] - 2,
                                                              self.dims[2] - 2]))
        i0 = ti.max(i0, 0)
        t = ti.math.clamp(f - ti.cast(i0, ti.f32), 0.0, 1.0)
        acc = 0.0
        for a, b, cc in ti.static(ti.ndrange(2, 2, 2)):
            ia = ti.min(i0[0] + a, self.dims[0] - 1)
            ib = ti.min(i0[1] + b, self.dims[1] - 1)
            ic = ti.min(i0[2] + cc, self.dims[2] - 1)
            wgt = (t[0] if a else 1.0 - t[0]) * (t[1] if b else 1.0 - t[1]) * (t[2] if cc else 1.0 - t[2])
            acc += wgt * self.table[ia, ib, ic, k]
        return acc

    @ti.func
    def near(self, xw) -> ti.i32:
        uvw, _ax = self._frame(xw)
        return self._in_reach(uvw)

    @ti.func
    def _in_reach(self, uvw) -> ti.i32:
        hit = 0
        for a in ti.static(range(3)):
            if self._across(uvw, a):
                hit = 1
        return hit

    @ti.func
    def _across(self, uvw, a: ti.template()) -> ti.i32:
        """Whether table axis a crosses a wall in reach (the glass's third axis, tangential, never)."""
        hit = 0
        if ti.static(self.kind == "box" or a < 2):
            hit = uvw[a] < 1.0
        return hit

    @ti.func
    def share(self, xw) -> ti.f32:
        """Density share S(x) (0 away from the walls)."""
        s = 0.0
        uvw, _ax = self._frame(xw)
        if self._in_reach(uvw):
            s = self._lookup(uvw, 0)
        return s

    @ti.func
    def gradient(self, xw):
        """G(x) = int_solid grad W: the walls' part of the colour gradient (1/m), world frame."""
        g = vec3(0.0)
        uvw, ax = self._frame(xw)
        if self._in_reach(uvw):
            g = ax @ vec3(self._lookup(uvw, 1), self._lookup(uvw, 2), self._lookup(uvw, 3))
        return g

    @ti.func
    def pressure_accel(self, xw, pi: ti.f32, pw: ti.f32, rhoi: ti.f32, gravity):
        """-sum_b m_b (p_i / rho_i^2 + p_b / rho_b^2) grad W_ib over the mirror particles, with
        p_b extrapolated from pw, the fluid's pressure at the particle (StatePressure.wall_pressure),
        and rho_b = rho_i:
            a = -(rho0 / rho_i^2) ((p_i + pw) G + rho_i M^T q),
        q = g - a_wall across the walls in reach, g along them."""
        a = vec3(0.0)
        uvw, ax = self._frame(xw)
        if self._in_reach(uvw):
            g = vec3(self._lookup(uvw, 1), self._lookup(uvw, 2), self._lookup(uvw, 3))
            # the pressure gradient is rho (g - Dv/Dt): across a wall the fluid follows the
            # wall's acceleration; along a free-slip wall it need not, so there gravity's alone
            # (the wall's dragged a teleported glass's water along its side walls, to 2.07 rho0;
            # the particle's own fed its acceleration back into its push along the floor). In a
            # steadily accelerated glass the mirror thus misses the along-wall part of rho a.
            q = ax.transpose() @ (gravity - self.c_acc[None])  # in the table's axes
            q_still = ax.transpose() @ gravity
            for k in ti.static(range(3)):
                if not self._across(uvw, k):
                    q[k] = q_still[k]
            mq = vec3(0.0)
            for k, l in ti.static(ti.ndrange(3, 3)):
                mq[l] += self._lookup(uvw, 4 + 3 * k + l) * q[k]
            # all of it, the part along a side wall too: the mirror particles stand in for the
            # neighbours the wall cuts off, whose pressure rises with depth; without that part a
            # side wall's first layer lacks a fifth of its support and the column churns
            f = (pi + pw) * g + rhoi * mq
            a = -(self.rho0 / (rhoi * rhoi)) * (ax @ f)
        return a

    @ti.func
    def viscous_accel(self, xw, v, rhoi: ti.f32, alpha_c_hs: ti.f32, hs2: ti.f32):
        """Monaghan's artificial viscosity with the mirror particles (free slip: the normal
        velocity relative to the wall mirrored): it damps the first layer's oscillation against
        the wall, which the full mirrored pressure drives, and is zero at rest."""
        a = vec3(0.0)
        uvw, ax = self._frame(xw)
        if self._in_reach(uvw):
            g = ax @ vec3(self._lookup(uvw, 1), self._lookup(uvw, 2), self._lookup(uvw, 3))
            gl = g.norm()
            d = ti.max(ti.min(uvw[0], ti.min(uvw[1], uvw[2])) * self.h, 0.05 * self.h)
            if ti.static(self.kind == "glass"):
                d = ti.max(ti.min(uvw[0], uvw[1]) * self.h, 0.05 * self.h)
            if gl > 0.0:
                vn = -(v - self.velocity_at(xw)).dot(g) / gl  # < 0: approaching the wall
                if vn < 0.0:
                    pi_ib = -alpha_c_hs * 4.0 * d * vn / (rhoi * (4.0 * d * d + 0.01 * hs2))
                    a = -self.rho0 * pi_ib * g
        return a
