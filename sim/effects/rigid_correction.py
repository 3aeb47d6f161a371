"""Removing a force field's total and torque, for surface-tension models whose force is not pairwise.

The unit that owns it defines `_raw(i)` (its acceleration before the correction) and `_weight(i)`
(how much of the correction particle i takes, e.g. the surface delta; 0 off the surface). The
correction is rigid: a_i -= w_i (A + alpha x (x_i - c)), with c the weighted centre,
A = F / W and alpha = J^-1 (T - c x F), J = sum w_i (|d_i|^2 1 - d_i d_i^T), d_i = x_i - c,
so that the corrected field has zero total force and zero torque: linear and angular momentum are
kept to round-off, and a field that is already balanced is left as it is.
"""

import taichi as ti

vec3 = ti.math.vec3


@ti.data_oriented
class RigidCorrection:
    def __init__(self, particles, unit):
        self.P = particles
        self.unit = unit
        self.shift = ti.Vector.field(3, ti.f32, shape=())
        self.alpha = ti.Vector.field(3, ti.f32, shape=())
        self.centre = ti.Vector.field(3, ti.f32, shape=())

    @ti.func
    def compute(self, n):
        """The force's total F and torque T (about the origin) and the correction's A, alpha, c
        (one serial loop: the sums are small next to the neighbour passes, and stay deterministic)."""
        P = self.P
        ti.loop_config(serialize=True)
        for _ in range(1):
            f = vec3(0.0)
            t = vec3(0.0)
            wsum = 0.0
            wx = vec3(0.0)
            for i in range(n):
                a = self.unit._raw(i)
                f += a
                t += P.x[i].cross(a)
                w = self.unit._weight(i)
                wsum += w
                wx += w * P.x[i]
            c = vec3(0.0)
            if wsum > 0.0:
                c = wx / wsum
            j = ti.math.mat3(0.0)
            for i in range(n):
                d = P.x[i] - c
                j += self.unit._weight(i) * (d.dot(d) * ti.math.eye(3) - d.outer_product(d))
            alpha = vec3(0.0)
            if wsum > 0.0 and abs(j.determinant()) > 1e-30:
                alpha = j.inverse() @ (t - c.cross(f))
            self.shift[None] = f / ti.max(wsum, 1e-30)
            self.alpha[None] = alpha
            self.centre[None] = c

    @ti.func
    def of(self, i):
        """The correction's share of particle i (to subtract from its acceleration)."""
        d = self.P.x[i] - self.centre[None]
        return self.unit._weight(i) * (self.shift[None] + self.alpha[None].cross(d))
