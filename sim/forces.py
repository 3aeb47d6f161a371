"""The force pass: gravity plus every unit's pair and particle terms, in one neighbour loop (the
neighbour loop is the step's memory traffic: one pass over the lists serves every effect).

With physics.energy_budget on, the pass also adds up the work each term does, sum_i m a_i . v_i dt
with v at the middle of the kick (v + a dt / 2: the kinetic energy's change in a symplectic Euler
kick, shared out by term), per unit and for gravity: `work()`. Kinetic energy then changes by the
sum of the terms (but for XSPH and the collisions), and the budget tells which term feeds a
motion that should die out. Off, it is not compiled.
"""

import taichi as ti


@ti.data_oriented
class ForcePass:
    phase = "forces"

    def __init__(self, particles, units: list, budget: bool = False):
        self.P = particles
        self.pairs = [u for u in units if hasattr(u, "pair")]
        self.singles = [u for u in units if hasattr(u, "particle")]
        self.budget = budget
        # the budget's terms: gravity, each unit's pair sum, each unit's particle term
        self.terms = (["gravity"] + [f"{type(u).__name__}.pair" for u in self.pairs]
                      + [f"{type(u).__name__}.particle" for u in self.singles])
        self.first_single = 1 + len(self.pairs)
        self.rows = len(self.terms) if budget else 1  # of the per-term accelerations (1: unused)
        self.work_j = ti.field(ti.f64, shape=len(self.terms)) if budget else None

    def work(self) -> dict[str, float]:
        """Joules done by each term since the build ({} without physics.energy_budget)."""
        if not self.budget:
            return {}
        return dict(zip(self.terms, (float(w) for w in self.work_j.to_numpy()), strict=True))

    @ti.func
    def run(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            a = P.gravity
            # each term's acceleration, for the budget
            parts = ti.Matrix.zero(ti.f32, self.rows, 3)
            if ti.static(self.budget):
                parts[0, :] = a
            if ti.static(len(self.pairs) > 0):
                xi = P.x[i]
                for k in range(P.grid.nnbr[i]):
                    j = P.grid.nbr[i, k]
                    d = xi - P.x[j]
                    gw = P.grad_w(d)
                    for q in ti.static(range(len(self.pairs))):
                        au = self.pairs[q].pair(i, j, d, gw)
                        if ti.static(self.budget):
                            parts[1 + q, :] += au
                        a += au
            for q in ti.static(range(len(self.singles))):
                au = self.singles[q].particle(i)
                if ti.static(self.budget):
                    parts[self.first_single + q, :] += au
                a += au
            if ti.static(self.budget):
                v_mid = P.v[i] + 0.5 * dt * a
                for q in ti.static(range(self.rows)):
                    w = parts[q, 0] * v_mid[0] + parts[q, 1] * v_mid[1] + parts[q, 2] * v_mid[2]
                    self.work_j[q] += ti.cast(P.mass * w * dt, ti.f64)
            P.acc[i] = a
