"""The static model as a user would write it with NumPy and SciPy, straight from the
moment formulas of docs/model.md section 3 (sum the moments about each joint, project them
on the joint axes) and solved by ``scipy.optimize.root`` with a finite-difference
Jacobian. It is the baseline of ``benchmarks/run.py`` and, being written
independently of the engine, a cross-check in ``tests/test_statics.py``.
"""

import numpy as np
from scipy.optimize import root


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


class NumpyTail:
    def __init__(self, params):
        self.p = params
        self.n = params.n_links
        self.ends = list(params.tie_off)
        alpha = np.pi + 2 * np.pi / 3 * np.arange(3)
        self.hole_dir = np.stack([np.cos(alpha), np.sin(alpha), np.zeros(3)], axis=1)

    def frames(self, q):
        p, n = self.p, self.n
        ez, ey, ex = np.eye(3)[2], np.eye(3)[1], np.eye(3)[0]
        R = [np.eye(3)]
        o = [None, np.zeros(3)]
        d = [-p.l_d2j0 * ez]
        c = [None]
        rho, gam = [None], [None]
        for i in range(1, n + 1):
            if i > 1:
                o.append(o[i - 1] + p.l_j2j * R[i - 1] @ ez)
            rho.append(R[i - 1] @ ey)
            R.append(R[i - 1] @ _ry(q[i - 1]) @ _rx(q[n + i - 1]))
            gam.append(R[i] @ ex)
            d.append(o[i] + p.l_j2d * R[i] @ ez)
            c.append(o[i] + p.l_j2c * R[i] @ ez)
        holes = [d[i] + (R[i] @ (p.r_hl * self.hole_dir.T)).T for i in range(n + 1)]
        return R, o, d, c, rho, gam, holes

    def delta(self, q):
        *_, holes = self.frames(q)
        ell = np.array([np.linalg.norm(holes[i - 1] - holes[i], axis=1) for i in range(1, self.n + 1)])
        return np.stack([(ell[:e] - self.p.l_h2h0).sum(axis=0) for e in self.ends], axis=1)

    def static_rows(self, q, T):
        p, n = self.p, self.n
        R, o, d, c, rho, gam, holes = self.frames(q)
        mass = np.asarray(p.mass)
        ex = np.eye(3)[0]
        rows = np.zeros(2 * n)
        for i in range(1, n + 1):
            M = np.zeros(3)
            for j in range(i, n + 1):  # gravity on links i..n
                M += np.cross(c[j] - o[i], -mass[j - 1] * p.g * ex)
            a = d[i - 1] + R[i - 1] @ np.asarray(p.p1)  # extension spring
            b = d[i] + R[i] @ np.asarray(p.p2)
            s = a - b
            L = np.linalg.norm(s)
            M += np.cross(b - o[i], (p.k_ex[i - 1] * (L - p.l_spg0) + p.f_spg0) * s / L)
            phi, theta = q[i - 1], q[n + i - 1]  # compression spring and stop
            cb = np.cos(phi) * np.cos(theta)
            nvec = R[i - 1] @ np.cross(np.eye(3)[2], _ry(phi) @ _rx(theta) @ np.eye(3)[2])
            sb = np.linalg.norm(nvec)
            beta = np.arctan2(sb, cb)
            if sb > 1e-12:
                M += -p.k_cp[i - 1] * beta / sb * nvec
                if beta > p.beta_lim:
                    M += -p.k0 * (beta - p.beta_lim) * nvec / sb
            for k, e in enumerate(self.ends):  # cables through subsegment i
                if e < i:
                    continue
                for jc in range(3):
                    u = holes[i - 1][jc] - holes[i][jc]
                    M += T[jc, k] * np.cross(holes[i][jc] - o[i], u / np.linalg.norm(u))
            rows[i - 1] = rho[i] @ M
            rows[n + i - 1] = gam[i] @ M
        return rows

    def solve_fixed(self, delta_des, taut, q0, t0, tol=1e-10):
        """Static solve with the tensioned pairs fixed (e.g. ((2, 3), (1, 2))); returns (q, T)."""
        n, S = self.n, len(self.ends)
        cables = [[c - 1 for c in segment] for segment in taut]

        def unpack(x):
            T = np.zeros((3, S))
            for k, (a, b) in enumerate(cables):
                T[a, k], T[b, k] = x[2 * n + 2 * k], x[2 * n + 2 * k + 1]
            return x[: 2 * n], T

        def residual(x):
            q, T = unpack(x)
            dl = self.delta(q)
            cons = [dl[j, k] - delta_des[j, k] for k, pair in enumerate(cables) for j in pair]
            return np.concatenate([self.static_rows(q, T), cons])

        x0 = np.concatenate([q0, [t0[j, k] for k, pair in enumerate(cables) for j in pair]])
        sol = root(residual, x0, method="hybr", tol=tol)
        q, T = unpack(sol.x)
        return q, T, sol.success, np.abs(residual(sol.x)).max()
