"""An extended-precision (mpmath) reference for relative equilibria (tests only).

The nine equations of :func:`gyricstab.core.eq53.relative_equilibrium_residual` (the products
of the system inertia in F_O, the force balance on each end mass in F_R), written again as
plain scalar mpmath code -- no numpy, no double-double tricks -- and solved by Newton's
method with a central-difference Jacobian at ``dps`` digits, the double inputs of the system
taken as exact.  It checks *precision* (it shares the formulation); the model itself is
checked against the equations of motion and the independent model.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np


def _dcm(t):
    c1, c2, c3 = mp.cos(t[0]), mp.cos(t[1]), mp.cos(t[2])
    s1, s2, s3 = mp.sin(t[0]), mp.sin(t[1]), mp.sin(t[2])
    return [[c2 * c3, c1 * s3 + s1 * s2 * c3, s1 * s3 - c1 * s2 * c3],
            [-c2 * s3, c1 * c3 - s1 * s2 * s3, s1 * c3 + c1 * s2 * s3],
            [s2, -s1 * c2, c1 * c2]]


class MPSystem:
    """The numbers of one (unbatched) SystemArrays as mpf."""

    def __init__(self, arrays):
        f = lambda v: mp.mpf(float(v))  # noqa: E731
        self.IR = [[f(arrays.body_inertia[i, j]) for j in range(3)] for i in range(3)]
        self.m = [f(x) for x in arrays.masses]
        mT = f(arrays.body_mass) + self.m[0] + self.m[1]
        self.mu = [[self.m[i] * ((1 if i == j else 0) - self.m[j] / mT) for j in range(2)]
                   for i in range(2)]
        self.tethers = []  # (mass index or -1 for P1-P2, attachment, l, k)
        for t in range(arrays.tether_mass.shape[0]):
            self.tethers.append((int(arrays.tether_mass[t]), [f(x) for x in arrays.attach[t]],
                                 f(arrays.length[t]), f(arrays.k[t])))
        if arrays.has_pp:
            self.tethers.append((-1, None, f(arrays.pp_length), f(arrays.pp_k)))
        self.w2 = f(arrays.rate) ** 2

    def residual(self, x, pinned=()):
        th, p = x[0:3], [x[3:6], x[6:9]]
        C = _dcm(th)
        o = [[C[r][k] for r in range(3)] for k in range(3)]  # o_k in F_R
        c = [[self.mu[i][0] * p[0][r] + self.mu[i][1] * p[1][r] for r in range(3)]
             for i in range(2)]
        inertia = [row[:] for row in self.IR]
        for i in range(2):
            for j in range(2):
                pp = sum(p[i][r] * p[j][r] for r in range(3))
                for a in range(3):
                    for b in range(3):
                        inertia[a][b] += self.mu[i][j] * ((pp if a == b else 0)
                                                          - p[i][a] * p[j][b])

        def prod(k, l):
            return sum(o[k][a] * inertia[a][b] * o[l][b] for a in range(3) for b in range(3))

        att = [prod(1, 2), prod(0, 2), prod(0, 1)]
        for j in pinned:
            att[j] = th[j]
        force = [[mp.mpf(0)] * 3 for _ in range(2)]
        tensions = []
        for i, a, length, k in self.tethers:
            d = ([p[i][r] - a[r] for r in range(3)] if i >= 0 else
                 [p[1][r] - p[0][r] for r in range(3)])
            s = mp.sqrt(sum(v * v for v in d))
            T = k * (s - length)
            tensions.append(T)
            for r in range(3):
                if i >= 0:
                    force[i][r] -= T * d[r] / s
                else:
                    force[0][r] += T * d[r] / s
                    force[1][r] -= T * d[r] / s
        res = list(att)
        for i in range(2):
            o2c = sum(o[1][r] * c[i][r] for r in range(3))
            o3c = sum(o[2][r] * c[i][r] for r in range(3))
            for r in range(3):
                res.append(force[i][r] - self.w2 * (o[1][r] * o2c - 3 * o[2][r] * o3c))
        return res, tensions


def mp_equilibrium(arrays, theta, p, pinned=(), dps: int = 40, iters: int = 3):
    """Newton at ``dps`` digits from a double solution ``(theta, p)`` (quadratic: 3 steps
    take 1e-16 to far below 1e-40).

    Returns
    -------
    theta (3,), p (2, 3), tensions (n_tethers,) : numpy arrays of float (rounded)
    residual : float, the largest |equation| after the last step (unscaled)
    """
    with mp.workdps(dps):
        sysm = MPSystem(arrays)
        x = [mp.mpf(float(v)) for v in np.concatenate([np.ravel(theta), np.ravel(p)])]
        h_rel = mp.mpf(10) ** (-(dps // 2))
        for _ in range(iters):
            r, _ = sysm.residual(x, pinned)
            J = mp.matrix(9, 9)
            for j in range(9):
                h = h_rel * (1 if j < 3 else max(1, abs(x[j])))
                xp, xm = list(x), list(x)
                xp[j] += h
                xm[j] -= h
                rp, _ = sysm.residual(xp, pinned)
                rm, _ = sysm.residual(xm, pinned)
                for i in range(9):
                    J[i, j] = (rp[i] - rm[i]) / (2 * h)
            step = mp.lu_solve(J, mp.matrix(r))
            x = [x[i] - step[i] for i in range(9)]
        r, tensions = sysm.residual(x, pinned)
        as_float = lambda v: np.array([float(e) for e in v])  # noqa: E731
        return (as_float(x[0:3]), as_float(x[3:9]).reshape(2, 3), as_float(tensions),
                float(max(abs(v) for v in r)))
