"""The force pass: gravity plus every unit's pair and particle terms, in one neighbour loop (the
neighbour loop is the step's memory traffic: one pass over the lists serves every effect)."""

import taichi as ti


@ti.data_oriented
class ForcePass:
    phase = "forces"

    def __init__(self, particles, units: list):
        self.P = particles
        self.pairs = [u for u in units if hasattr(u, "pair")]
        self.singles = [u for u in units if hasattr(u, "particle")]

    @ti.func
    def run(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            a = P.gravity
            if ti.static(len(self.pairs) > 0):
                xi = P.x[i]
                for k in range(P.grid.nnbr[i]):
                    j = P.grid.nbr[i, k]
                    d = xi - P.x[j]
                    gw = P.grad_w(d)
                    for u in ti.static(self.pairs):
                        a += u.pair(i, j, d, gw)
            for u in ti.static(self.singles):
                a += u.particle(i)
            P.acc[i] = a
