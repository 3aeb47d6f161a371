"""Time integration (symplectic Euler): velocities from the accelerations, positions from the
velocities, then the container and the world push escaping particles back; and the reductions the
host reads after each substep (time-step limits and failure checks)."""

import taichi as ti

vec3 = ti.math.vec3
REDUCE_BLOCK = 256


@ti.data_oriented
class Motion:
    def __init__(self, particles, walls):
        self.P = particles
        self.W = walls
        # max |v|^2, max |a|^2, max rho, non-finite count, escaped count
        self.red = ti.Vector.field(5, ti.f32, shape=())
        blocks = (particles.capacity + REDUCE_BLOCK - 1) // REDUCE_BLOCK
        self.red_block = ti.Vector.field(3, ti.f32, shape=blocks)
        self.red_block_i = ti.Vector.field(2, ti.i32, shape=blocks)

    @ti.func
    def kick(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_light)
        for i in range(n):
            P.v[i] += dt * P.acc[i]

    @ti.func
    def margin(self, i) -> ti.f32:
        """A margin of its own for each particle (from its id): particles pushed back into the
        same corner must not land on one point, where SPH cannot part them again."""
        spread = ti.math.fract(ti.cast(self.P.ids[i], ti.f32) * 0.6180339887)
        return self.W.margin * (1.0 + 0.2 * spread)

    @ti.func
    def drift(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            v = P.v[i]
            x = P.x[i] + dt * v
            margin = self.margin(i)
            if ti.static(self.W.active):
                x, v = self.W.collide(x, v, margin)
            for axis in ti.static(range(3)):
                lo = P.world_lo[axis] + margin
                hi = P.world_hi[axis] - margin
                if x[axis] < lo:
                    x[axis] = lo
                    v[axis] = ti.max(v[axis], 0.0)
                elif x[axis] > hi:
                    x[axis] = hi
                    v[axis] = ti.min(v[axis], 0.0)
            P.x[i] = x
            P.v[i] = v

    @ti.func
    def reduce(self, n, dt):
        """Blocks reduce in parallel, then one serial pass over the blocks (contended float
        atomics would cost as much as a density pass)."""
        P = self.P
        nb = (n + REDUCE_BLOCK - 1) // REDUCE_BLOCK
        ti.loop_config(serialize=P.serial_light)
        for b in range(nb):
            m = vec3(0.0)
            bad = 0
            out = 0
            for i in range(b * REDUCE_BLOCK, ti.min(n, (b + 1) * REDUCE_BLOCK)):
                v2 = P.v[i].dot(P.v[i])
                a2 = P.acc[i].dot(P.acc[i])
                x = P.x[i]
                if v2 == v2 and v2 < 1e30 and a2 == a2 and x.dot(x) == x.dot(x):
                    m = ti.max(m, vec3(v2, a2, P.rho[i]))
                else:
                    bad += 1
                outside = 0
                for axis in ti.static(range(3)):
                    if x[axis] < P.world_lo[axis] or x[axis] > P.world_hi[axis]:
                        outside = 1
                if ti.static(self.W.active):
                    outside = ti.max(outside, self.W.escaped(x))
                out += outside
            self.red_block[b] = m
            self.red_block_i[b] = ti.math.ivec2(bad, out)
        ti.loop_config(serialize=True)
        for _ in range(1):
            m = vec3(0.0)
            c = ti.math.ivec2(0)
            for b in range(nb):
                m = ti.max(m, self.red_block[b])
                c += self.red_block_i[b]
            self.red[None] = ti.Vector([m[0], m[1], m[2], ti.cast(c[0], ti.f32), ti.cast(c[1], ti.f32)])
