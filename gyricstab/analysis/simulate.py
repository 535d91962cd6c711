"""Nonlinear simulation of the tethered antenna (Eq. 39), and :func:`confirm`.

:func:`simulate` integrates the first-order equations ``Y' = f(t, Y)`` of
:mod:`gyricstab.core.dynamics` from the nadir-pointing equilibrium plus a perturbation, with an
implicit (stiff) method and an analytic Jacobian; :func:`confirm` starts it along each
attitude mode of the linear model (Eq. 54), fits the frequency and growth rate of the
response and compares them with the linear eigenvalue.

The state is ``Y = (w_R, p1', p2', theta, p1, p2)`` (see :mod:`gyricstab.core.dynamics`).  Results
are reported in the coordinates of the linear model, ``theta1 .. p2_z`` [rad, m] and their
rates ``theta1_dot .. p2_z_dot`` [rad/s, m/s].

Tension-only tethers
    Each tether is integrated as either *taut* (tension ``k (s - l) + d s'``) or *slack*
    (no force); a zero crossing of that tension is located by the solver's event detection
    and the integration restarts there with the tether switched, so slack/taut transitions
    are located to the root-finder's precision, not smeared over a step.
Euler angles
    The 1-2-3 angles are singular at ``theta2 = +-90 deg``: the integration stops with a
    :class:`~gyricstab.errors.SimulationError` naming the time when ``|theta2|`` reaches
    ``euler_limit`` (default 89 deg); the error carries the motion up to then as ``.result``.
Default absolute tolerance
    ``atol = rtol * scale`` per component, with scale ``w_c`` [rad/s] for w_R, ``w_c L``
    [m/s] for p_i', 1 [rad] for theta and ``L`` [m] for p_i, where ``L`` is the largest
    end-mass distance from the body at equilibrium.
Jacobi integral
    On a circular orbit the motion relative to the orbital frame (rotating at the constant
    rate w_c) conserves, without damping, ``J = T - w_o . H + V_g + U``: the kinetic energy
    T of the motion about the centroid, minus the orbital angular velocity dotted with the
    centroidal angular momentum H (Eq. 9), plus the first-order tidal potential
    ``V_g = (w_c^2 / 2) (3 o3 . I_R o3 + sum_ij mu_ij (p_i . p_j - 3 (o3 . p_i)(o3 . p_j)))``
    (its gradients are exactly the tidal terms of Eqs. 30d-e), plus the strain energy
    ``k (s - l)^2 / 2`` of every taut tether.  Tether damping makes it decrease.

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.analysis.simulate import simulate
>>> res = simulate(gs.plate_antenna(length=120.0, width=80.0), orbits=0.5,
...                initial={"theta2": 1e-3}, samples_per_orbit=40)
>>> res.q.shape
(21, 9)
>>> bool(abs(res.state("theta2")).max() < 2e-3)
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core.dynamics import EquationsOfMotion, dcm_123, euler_rate_matrix, skew
from ..errors import ParameterError, SimulationError
from ..theory.stability import assess
from .equilibrium import equilibrium as solve_equilibrium
from .linearize import COORDINATES, linearize

__all__ = [
    "STATE_NAMES",
    "ConfirmReport",
    "LinearMode",
    "SimulationResult",
    "confirm",
    "jacobi_integral",
    "linear_modes",
    "simulate",
]

#: Names of the 18 perturbation components: the coordinates and their rates.
STATE_NAMES = (*COORDINATES, *(f"{c}_dot" for c in COORDINATES))

_METHODS = ("Radau", "BDF", "LSODA", "RK45", "DOP853", "RK23")
_IMPLICIT = ("Radau", "BDF")
_EYE3 = np.eye(3)


# --------------------------------------------------------------------------------------
# The right-hand side and its Jacobian
# --------------------------------------------------------------------------------------
class _Model:
    """Fast real-valued f(t, Y) and its analytic Jacobian, for one system.

    The physics is that of :class:`gyricstab.core.dynamics.EquationsOfMotion` (the tests check
    that both agree, and the Jacobian against a complex-step differentiation of it); here it
    is written out on Python floats, which is several times faster for 18 states.
    ``active`` (one bool per tether, internal order) says which tethers are taut; ``None``
    applies the tension-only law pointwise (or the two-sided law if ``tension_only`` is off).
    """

    def __init__(self, system, tension_only: bool = True):
        self.eom = EquationsOfMotion(system, tension_only=tension_only)
        a = self.eom.arrays
        self.arrays = a
        self.tension_only = tension_only
        self.n = float(a.rate)
        self.e = float(a.eccentricity)
        mu = a.reduced_masses
        self.mu = mu
        self.mu11, self.mu12, self.mu22 = float(mu[0, 0]), float(mu[0, 1]), float(mu[1, 1])
        mi = np.linalg.inv(mu)
        self.mi11, self.mi12, self.mi22 = float(mi[0, 0]), float(mi[0, 1]), float(mi[1, 1])
        self.mu_inv = mi
        self.IR = a.body_inertia
        self.IR_list = a.body_inertia.tolist()
        self.IRi = np.linalg.inv(a.body_inertia)
        self.IRi_list = self.IRi.tolist()
        self.body = [
            (int(m), *map(float, att), float(k), float(l), float(d))
            for m, att, k, l, d in zip(a.tether_mass, a.attach, a.k, a.length, a.d, strict=True)
        ]
        self.has_pp = bool(a.has_pp)
        self.pp = (float(a.pp_k), float(a.pp_length), float(a.pp_d))
        self.n_tethers = a.n_tethers
        self.nfev = 0
        self.njev = 0

    # -- orbit ---------------------------------------------------------------------------
    def orbit(self, t: float) -> tuple[float, float]:
        """(nu', mu / R^3) at time t."""
        if self.e == 0.0:
            return self.n, self.n * self.n
        _, nu_dot, _, grav = self.eom.orbit_state(t)
        return nu_dot, grav

    # -- tethers -------------------------------------------------------------------------
    def smooth_tensions(self, y) -> list[float]:
        """``k (s - l) + d s'`` of every tether (internal order), whatever its sign."""
        Y = y.tolist() if isinstance(y, np.ndarray) else y
        out = []
        for m, a1, a2, a3, k, l, d in self.body:
            o = 12 + 3 * m
            x1, x2, x3 = Y[o] - a1, Y[o + 1] - a2, Y[o + 2] - a3
            s = math.sqrt(x1 * x1 + x2 * x2 + x3 * x3)
            v = 3 + 3 * m
            out.append(k * (s - l) + d * (x1 * Y[v] + x2 * Y[v + 1] + x3 * Y[v + 2]) / s)
        if self.has_pp:
            k, l, d = self.pp
            x1, x2, x3 = Y[15] - Y[12], Y[16] - Y[13], Y[17] - Y[14]
            s = math.sqrt(x1 * x1 + x2 * x2 + x3 * x3)
            out.append(k * (s - l) + d * (x1 * (Y[6] - Y[3]) + x2 * (Y[7] - Y[4])
                                          + x3 * (Y[8] - Y[5])) / s)
        return out

    def tension_event(self, j: int):
        """Event function: the smooth tension of tether j (internal order)."""
        if j < len(self.body):
            m, a1, a2, a3, k, l, d = self.body[j]
            o, v = 12 + 3 * m, 3 + 3 * m

            def ev(t, y):
                x1, x2, x3 = y[o] - a1, y[o + 1] - a2, y[o + 2] - a3
                s = math.sqrt(x1 * x1 + x2 * x2 + x3 * x3)
                return k * (s - l) + d * (x1 * y[v] + x2 * y[v + 1] + x3 * y[v + 2]) / s
        else:
            k, l, d = self.pp

            def ev(t, y):
                x1, x2, x3 = y[15] - y[12], y[16] - y[13], y[17] - y[14]
                s = math.sqrt(x1 * x1 + x2 * x2 + x3 * x3)
                return k * (s - l) + d * (x1 * (y[6] - y[3]) + x2 * (y[7] - y[4])
                                          + x3 * (y[8] - y[5])) / s
        return ev

    def _taut(self, j: int, T: float, active) -> bool:
        if active is not None:
            return active[j]
        return T > 0.0 or not self.tension_only

    # -- f(t, Y) -------------------------------------------------------------------------
    def f(self, t: float, y: np.ndarray, active=None) -> np.ndarray:
        self.nfev += 1
        (w1, w2, w3, a1, a2, a3, b1, b2, b3, t1, t2, t3,
         x1, x2, x3, z1, z2, z3) = y.tolist()
        nu_dot, G = self.orbit(t)
        m11, m12, m22 = self.mu11, self.mu12, self.mu22
        # c_i = sum_j mu_ij p_j, and their rates
        c11, c12, c13 = m11 * x1 + m12 * z1, m11 * x2 + m12 * z2, m11 * x3 + m12 * z3
        c21, c22, c23 = m12 * x1 + m22 * z1, m12 * x2 + m22 * z2, m12 * x3 + m22 * z3
        d11, d12, d13 = m11 * a1 + m12 * b1, m11 * a2 + m12 * b2, m11 * a3 + m12 * b3
        d21, d22, d23 = m12 * a1 + m22 * b1, m12 * a2 + m22 * b2, m12 * a3 + m22 * b3
        # system inertia, Eq. 30f: I_R + sum_i (p_i . c_i) 1 - p_i c_i^T
        pc = x1 * c11 + x2 * c12 + x3 * c13 + z1 * c21 + z2 * c22 + z3 * c23
        R = self.IR_list
        I11 = R[0][0] + pc - (x1 * c11 + z1 * c21)
        I22 = R[1][1] + pc - (x2 * c12 + z2 * c22)
        I33 = R[2][2] + pc - (x3 * c13 + z3 * c23)
        I12 = R[0][1] - (x1 * c12 + z1 * c22)
        I13 = R[0][2] - (x1 * c13 + z1 * c23)
        I23 = R[1][2] - (x2 * c13 + z2 * c23)
        # attitude: o2, o3 in F_R (columns 2 and 3 of C_RO)
        s1, k1 = math.sin(t1), math.cos(t1)
        s2, k2 = math.sin(t2), math.cos(t2)
        s3, k3 = math.sin(t3), math.cos(t3)
        o21, o22, o23 = k1 * s3 + s1 * s2 * k3, k1 * k3 - s1 * s2 * s3, -s1 * k2
        o31, o32, o33 = s1 * s3 - k1 * s2 * k3, s1 * k3 + k1 * s2 * s3, k1 * k2
        # N_s (Eq. 30b)
        Iw1 = I11 * w1 + I12 * w2 + I13 * w3
        Iw2 = I12 * w1 + I22 * w2 + I23 * w3
        Iw3 = I13 * w1 + I23 * w2 + I33 * w3
        cpd = c11 * a1 + c12 * a2 + c13 * a3 + c21 * b1 + c22 * b2 + c23 * b3
        cw1 = c11 * w1 + c12 * w2 + c13 * w3
        cw2 = c21 * w1 + c22 * w2 + c23 * w3
        ns1 = w2 * Iw3 - w3 * Iw2 + 2.0 * (w1 * cpd - a1 * cw1 - b1 * cw2)
        ns2 = w3 * Iw1 - w1 * Iw3 + 2.0 * (w2 * cpd - a2 * cw1 - b2 * cw2)
        ns3 = w1 * Iw2 - w2 * Iw1 + 2.0 * (w3 * cpd - a3 * cw1 - b3 * cw2)
        # gravity torque (Eq. 30d)
        Io1 = I11 * o31 + I12 * o32 + I13 * o33
        Io2 = I12 * o31 + I22 * o32 + I23 * o33
        Io3 = I13 * o31 + I23 * o32 + I33 * o33
        G3 = 3.0 * G
        r01 = G3 * (o32 * Io3 - o33 * Io2) - ns1
        r02 = G3 * (o33 * Io1 - o31 * Io3) - ns2
        r03 = G3 * (o31 * Io2 - o32 * Io1) - ns3
        # end masses: g_i - N_i (Eqs. 30c, 30e)
        ww = w1 * w1 + w2 * w2 + w3 * w3
        out = []
        for cx, cy, cz, dx, dy, dz, cw in ((c11, c12, c13, d11, d12, d13, cw1),
                                           (c21, c22, c23, d21, d22, d23, cw2)):
            oc = 3.0 * (o31 * cx + o32 * cy + o33 * cz)
            # -G (c - 3 o3 (o3.c)) - 2 w x cdot - (w (w.c) - c |w|^2)
            out.append(-G * (cx - oc * o31) - 2.0 * (w2 * dz - w3 * dy) - (w1 * cw - cx * ww))
            out.append(-G * (cy - oc * o32) - 2.0 * (w3 * dx - w1 * dz) - (w2 * cw - cy * ww))
            out.append(-G * (cz - oc * o33) - 2.0 * (w1 * dy - w2 * dx) - (w3 * cw - cz * ww))
        # tether forces (Eqs. 24-27)
        Y = (0, 0, 0, a1, a2, a3, b1, b2, b3, 0, 0, 0, x1, x2, x3, z1, z2, z3)
        for j, (m, q1, q2, q3, k, l, d) in enumerate(self.body):
            o, v = 12 + 3 * m, 3 + 3 * m
            e1, e2, e3 = Y[o] - q1, Y[o + 1] - q2, Y[o + 2] - q3
            s = math.sqrt(e1 * e1 + e2 * e2 + e3 * e3)
            T = k * (s - l) + d * (e1 * Y[v] + e2 * Y[v + 1] + e3 * Y[v + 2]) / s
            if self._taut(j, T, active):
                g = T / s
                i0 = 3 * m
                out[i0] -= g * e1
                out[i0 + 1] -= g * e2
                out[i0 + 2] -= g * e3
        if self.has_pp:
            k, l, d = self.pp
            e1, e2, e3 = z1 - x1, z2 - x2, z3 - x3
            s = math.sqrt(e1 * e1 + e2 * e2 + e3 * e3)
            T = k * (s - l) + d * (e1 * (b1 - a1) + e2 * (b2 - a2) + e3 * (b3 - a3)) / s
            if self._taut(len(self.body), T, active):
                g = T / s
                out[0] += g * e1
                out[1] += g * e2
                out[2] += g * e3
                out[3] -= g * e1
                out[4] -= g * e2
                out[5] -= g * e3
        r11, r12, r13, r21, r22, r23 = out
        # solve M v' = rhs through M = S^T B S (see EquationsOfMotion.solve_mass)
        q1 = r01 - (x2 * r13 - x3 * r12) - (z2 * r23 - z3 * r22)
        q2 = r02 - (x3 * r11 - x1 * r13) - (z3 * r21 - z1 * r23)
        q3 = r03 - (x1 * r12 - x2 * r11) - (z1 * r22 - z2 * r21)
        Ri = self.IRi_list
        wd1 = Ri[0][0] * q1 + Ri[0][1] * q2 + Ri[0][2] * q3
        wd2 = Ri[1][0] * q1 + Ri[1][1] * q2 + Ri[1][2] * q3
        wd3 = Ri[2][0] * q1 + Ri[2][1] * q2 + Ri[2][2] * q3
        n11, n12, n22 = self.mi11, self.mi12, self.mi22
        pa1 = n11 * r11 + n12 * r21 + (x2 * wd3 - x3 * wd2)
        pa2 = n11 * r12 + n12 * r22 + (x3 * wd1 - x1 * wd3)
        pa3 = n11 * r13 + n12 * r23 + (x1 * wd2 - x2 * wd1)
        pb1 = n12 * r11 + n22 * r21 + (z2 * wd3 - z3 * wd2)
        pb2 = n12 * r12 + n22 * r22 + (z3 * wd1 - z1 * wd3)
        pb3 = n12 * r13 + n22 * r23 + (z1 * wd2 - z2 * wd1)
        # Euler kinematics: theta' = Pi^-1 (w_R + nu' o2)
        u1, u2 = w1 + nu_dot * o21, w2 + nu_dot * o22
        A = k3 * u1 - s3 * u2
        return np.array([
            wd1, wd2, wd3, pa1, pa2, pa3, pb1, pb2, pb3,
            A / k2, s3 * u1 + k3 * u2, w3 + nu_dot * o23 - s2 / k2 * A,
            a1, a2, a3, b1, b2, b3,
        ])

    # -- analytic Jacobian -----------------------------------------------------------------
    def jac(self, t: float, y: np.ndarray, active=None) -> np.ndarray:
        """d f / d Y (18 x 18), derived by hand (see the module notes in the tests)."""
        self.njev += 1
        y = np.asarray(y, dtype=float)
        nu_dot, G = self.orbit(t)
        w = y[0:3]
        pd = y[3:9].reshape(2, 3)
        th = y[9:12]
        p = y[12:18].reshape(2, 3)
        mu = self.mu
        c = mu @ p
        cd = mu @ pd
        inertia = self.IR + (p * c).sum() * _EYE3 - p.T @ c
        s1, k1 = math.sin(th[0]), math.cos(th[0])
        s2, k2 = math.sin(th[1]), math.cos(th[1])
        s3, k3 = math.sin(th[2]), math.cos(th[2])
        o2 = np.array([k1 * s3 + s1 * s2 * k3, k1 * k3 - s1 * s2 * s3, -s1 * k2])
        o3 = np.array([s1 * s3 - k1 * s2 * k3, s1 * k3 + k1 * s2 * s3, k1 * k2])
        do2 = np.array([  # columns: d o2 / d theta_j
            [-s1 * s3 + k1 * s2 * k3, s1 * k2 * k3, k1 * k3 - s1 * s2 * s3],
            [-s1 * k3 - k1 * s2 * s3, -s1 * k2 * s3, -k1 * s3 - s1 * s2 * k3],
            [-k1 * k2, s1 * s2, 0.0],
        ])
        do3 = np.array([
            [k1 * s3 + s1 * s2 * k3, -k1 * k2 * k3, s1 * k3 + k1 * s2 * s3],
            [k1 * k3 - s1 * s2 * s3, k1 * k2 * s3, -s1 * s3 + k1 * s2 * k3],
            [-s1 * k2, -k1 * s2, 0.0],
        ])
        wx = skew(w)
        Iw = inertia @ w
        Io3 = inertia @ o3
        o3x = skew(o3)

        def dIv(v, k):  # d (I(p) v) / d p_k at fixed v
            return 2.0 * np.outer(v, c[k]) - (c[k] @ v) * _EYE3 - np.outer(c[k], v)

        Jr = np.zeros((9, 18))
        # torque equation: r0 = g_s - N_s
        Jr[0:3, 0:3] = -(-skew(Iw) + wx @ inertia
                         + 2.0 * ((c * pd).sum() * _EYE3 - pd.T @ c))
        Jr[0:3, 9:12] = 3.0 * G * (o3x @ inertia - skew(Io3)) @ do3
        for k in range(2):
            ck = c[k]
            Jr[0:3, 3 + 3 * k:6 + 3 * k] = -2.0 * (np.outer(w, ck) - (ck @ w) * _EYE3)
            Jr[0:3, 12 + 3 * k:15 + 3 * k] = (
                3.0 * G * o3x @ dIv(o3, k)
                - wx @ dIv(w, k) - 2.0 * (np.outer(w, cd[k]) - np.outer(cd[k], w))
            )
        tidal = _EYE3 - 3.0 * np.outer(o3, o3)
        wxwx = wx @ wx
        for i in range(2):
            r = slice(3 + 3 * i, 6 + 3 * i)
            ci = c[i]
            Jr[r, 0:3] = -(-2.0 * skew(cd[i]) + (w @ ci) * _EYE3 + np.outer(w, ci)
                           - 2.0 * np.outer(ci, w))
            Jr[r, 9:12] = 3.0 * G * ((o3 @ ci) * _EYE3 + np.outer(o3, ci)) @ do3
            for k in range(2):
                Jr[r, 3 + 3 * k:6 + 3 * k] = -2.0 * mu[i, k] * wx
                Jr[r, 12 + 3 * k:15 + 3 * k] = -G * mu[i, k] * tidal - mu[i, k] * wxwx
        # tethers: force f = -T u on the mass at the far end of x
        Yl = y.tolist()
        T_all = self.smooth_tensions(Yl)
        for j, (m, q1, q2, q3, k, _l, d) in enumerate(self.body):
            if not self._taut(j, T_all[j], active):
                continue
            dfx, dfv = _tether_block(p[m] - (q1, q2, q3), pd[m], k, d, T_all[j])
            r = slice(3 + 3 * m, 6 + 3 * m)
            Jr[r, 12 + 3 * m:15 + 3 * m] += dfx
            Jr[r, 3 + 3 * m:6 + 3 * m] += dfv
        if self.has_pp and self._taut(len(self.body), T_all[-1], active):
            k, _l, d = self.pp
            dfx, dfv = _tether_block(p[1] - p[0], pd[1] - pd[0], k, d, T_all[-1])
            for i, si in ((0, -1.0), (1, 1.0)):
                for kk, sk in ((0, -1.0), (1, 1.0)):
                    Jr[3 + 3 * i:6 + 3 * i, 12 + 3 * kk:15 + 3 * kk] += si * sk * dfx
                    Jr[3 + 3 * i:6 + 3 * i, 3 + 3 * kk:6 + 3 * kk] += si * sk * dfv
        # v' = M(p)^-1 rhs: apply the factored inverse to the columns ...
        J = np.zeros((18, 18))
        J[0:9] = self._solve_columns(p, Jr)
        # ... plus the dependence of M^-1 on p, at fixed rhs
        # (rhs = M(p) v', with v' from f itself so that the tether switching agrees)
        rhs = self.eom.mass_matrix(p) @ self.f(t, y, active)[0:9]
        self.nfev -= 1
        rk = rhs[3:9].reshape(2, 3)
        wdot = self.IRi @ (rhs[0:3] - np.cross(p[0], rk[0]) - np.cross(p[1], rk[1]))
        for k in range(2):
            dwd = self.IRi @ skew(rk[k])
            cols = slice(12 + 3 * k, 15 + 3 * k)
            J[0:3, cols] += dwd
            for i in range(2):
                blk = skew(p[i]) @ dwd
                if i == k:
                    blk = blk - skew(wdot)
                J[3 + 3 * i:6 + 3 * i, cols] += blk
        # Euler kinematics
        u = w + nu_dot * o2
        A = k3 * u[0] - s3 * u[1]
        B = s3 * u[0] + k3 * u[1]
        E = np.array([[k3 / k2, -s3 / k2, 0.0], [s3, k3, 0.0],
                      [-k3 * s2 / k2, s3 * s2 / k2, 1.0]])
        dE = np.array([[0.0, A * s2 / k2**2, -B / k2], [0.0, 0.0, A],
                       [0.0, -A / k2**2, B * s2 / k2]])
        J[9:12, 0:3] = E
        J[9:12, 9:12] = dE + nu_dot * E @ do2
        J[12:18, 3:9] = np.eye(6)
        return J

    def _solve_columns(self, p: np.ndarray, X: np.ndarray) -> np.ndarray:
        """M(p)^-1 X for a 9 x m matrix X, through the factorization."""
        torque = X[0:3] - skew(p[0]) @ X[3:6] - skew(p[1]) @ X[6:9]
        wd = self.IRi @ torque
        Z = np.einsum("ij,jkm->ikm", self.mu_inv, X[3:9].reshape(2, 3, -1))
        out = np.empty_like(X)
        out[0:3] = wd
        out[3:6] = Z[0] + skew(p[0]) @ wd
        out[6:9] = Z[1] + skew(p[1]) @ wd
        return out


def _tether_block(x: np.ndarray, xd: np.ndarray, k: float, d: float, T: float):
    """Jacobians of the force ``-T u`` (u = x / s) on a tether's end: d/dx and d/dx'."""
    s = math.sqrt(x @ x)
    u = x / s
    P = _EYE3 - np.outer(u, u)
    dT = k * u + (d / s) * (P @ xd)
    return -np.outer(u, dT) - (T / s) * P, -d * np.outer(u, u)


# --------------------------------------------------------------------------------------
# Linear modes (the reference for initial conditions and for confirm())
# --------------------------------------------------------------------------------------
_AXES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class LinearMode:
    """One eigenvalue of the linear model (Eq. 54) and its eigenvector.

    Attributes
    ----------
    index : int
        Position in ``LinearizedSystem.eigenvalues()`` (sorted by imaginary, then real part).
    eigenvalue : complex
        [rad/s].
    vector : ndarray (18,) complex
        Eigenvector on x = (dq, dq'), dq = (theta [rad], p1 [m], p2 [m]).  For a zero
        eigenvalue without a second eigenvector (a drift) it is the generalized eigenvector
        ``w`` with ``A w = v`` (``v`` in :attr:`drift_vector`): the linear motion from
        ``x0 = w`` is ``x(t) = w + t v``.
    attitude_fraction : float
        Share of the mode's kinetic-energy norm in the attitude coordinates (0..1).
    label : str
        ``"roll"``, ``"pitch"``, ``"yaw"`` (dominant attitude angle) or ``"p1_x"`` ... (the
        dominant end-mass coordinate of a tether mode), with ``" drift"`` for a defective
        zero eigenvalue.
    drift_vector : ndarray (18,) or None
    """

    index: int
    eigenvalue: complex
    vector: np.ndarray
    attitude_fraction: float
    label: str
    drift_vector: np.ndarray | None = None

    @property
    def is_attitude(self) -> bool:
        """Whether the attitude coordinates carry most of the mode."""
        return self.attitude_fraction > 0.5

    @property
    def is_drift(self) -> bool:
        """A defective zero eigenvalue: the linear motion grows linearly in time."""
        return self.drift_vector is not None


def linear_modes(system, lin=None, zero_tol: float = 1e-7) -> list[LinearMode]:
    """The modes of the linear model of ``system``, in the order of its eigenvalues.

    Parameters
    ----------
    system : TetheredSystem
    lin : LinearizedSystem, optional
        Its linearization (computed when omitted).
    zero_tol : float
        An eigenvalue with ``|lambda| < zero_tol * w_c`` counts as zero; if zero has fewer
        eigenvectors than its multiplicity the mode is a drift (see :class:`LinearMode`).

    Returns
    -------
    list of LinearMode

    Examples
    --------
    >>> import gyricstab as gs
    >>> modes = linear_modes(gs.plate_antenna())
    >>> sorted({m.label for m in modes if m.is_attitude})
    ['pitch', 'roll', 'yaw', 'yaw drift']
    """
    if lin is None:
        lin = linearize(system)
    A = lin.state_matrix()
    lam, vec = np.linalg.eig(A)
    order = np.lexsort((lam.real, lam.imag))
    lam, vec = lam[order], vec[:, order]
    n = system.orbit.mean_motion
    M = lin.mass
    weight_att = M[0:3, 0:3]
    weight_p = M[3:9, 3:9]
    zero = np.flatnonzero(np.abs(lam) < zero_tol * n)
    drift = {}
    if zero.size:
        # null space of A and a Jordan chain on it
        _, sv, Vh = np.linalg.svd(A)
        null = Vh[sv < 1e-9 * sv.max()].conj().T
        if null.shape[1] < zero.size:
            for col in range(null.shape[1]):
                v = null[:, col]
                w, *_ = np.linalg.lstsq(A, v, rcond=None)
                if np.linalg.norm(A @ w - v) < 1e-6 * np.linalg.norm(v):
                    drift[col] = (v, w)
    modes = []
    drift_items = list(drift.values())
    for k, (value, v) in enumerate(zip(lam, vec.T, strict=True)):
        dv = None
        if k in zero and drift_items:
            dv, v = drift_items.pop(0)
            value = 0.0 + 0.0j
        dq = v[0:9] if dv is None else dv[0:9]
        # a kinetic-energy-like norm: |lambda|^2 dq^H M dq, split by block
        ea = float(np.real(dq[0:3].conj() @ weight_att @ dq[0:3]))
        ep = float(np.real(dq[3:9].conj() @ weight_p @ dq[3:9]))
        frac = ea / (ea + ep) if ea + ep > 0 else 0.0
        if frac > 0.5:
            scaled = np.abs(dq[0:3]) * np.sqrt(np.diag(weight_att))
            label = _AXES[int(np.argmax(scaled))]
        else:
            label = COORDINATES[3 + int(np.argmax(np.abs(dq[3:9])))]
        if dv is not None:
            label += " drift"
        modes.append(LinearMode(k, complex(value), v, frac, label, dv))
    return modes


def _mode_state(mode: LinearMode, amplitude: float, rate: float) -> np.ndarray:
    """Real initial perturbation x0 (18,) along a mode, its dominant coordinate = amplitude."""
    v = mode.drift_vector if mode.is_drift else mode.vector
    part = slice(0, 3) if mode.is_attitude else slice(3, 9)
    k = part.start + int(np.argmax(np.abs(v[part])))
    if mode.is_drift:
        # x(t) = s (w + t v): the dominant coordinate drifts by `amplitude` per radian of orbit
        return np.real(amplitude * rate / v[k] * mode.vector)
    alpha = amplitude / v[k]
    return np.real(alpha * v)


# --------------------------------------------------------------------------------------
# Conversions between the state Y and the coordinates (q, q')
# --------------------------------------------------------------------------------------
def _state_from_q(q: np.ndarray, qdot: np.ndarray, nu_dot: float) -> np.ndarray:
    """Y from the coordinates and their rates (Eq. 36: w_R = Pi theta' - nu' C e2)."""
    theta = q[0:3]
    w = euler_rate_matrix(theta) @ qdot[0:3] - nu_dot * dcm_123(theta)[:, 1]
    return np.concatenate([w, qdot[3:9], theta, q[3:9]])


def _q_from_states(Y: np.ndarray, nu_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q, q') of shape (N, 9) from states Y (N, 18)."""
    theta = Y[:, 9:12]
    C = dcm_123(theta)
    omega = Y[:, 0:3] + nu_dot[:, None] * C[:, :, 1]
    c2, c3 = np.cos(theta[:, 1]), np.cos(theta[:, 2])
    s2, s3 = np.sin(theta[:, 1]), np.sin(theta[:, 2])
    A = c3 * omega[:, 0] - s3 * omega[:, 1]
    th_dot = np.stack([A / c2, s3 * omega[:, 0] + c3 * omega[:, 1], omega[:, 2] - s2 / c2 * A], 1)
    q = np.concatenate([theta, Y[:, 12:18]], 1)
    qdot = np.concatenate([th_dot, Y[:, 3:9]], 1)
    return q, qdot


def jacobi_integral(system, Y: np.ndarray, tension_only: bool = True) -> np.ndarray:
    """The Jacobi integral [J] of states ``Y`` (..., 18) on the circular orbit of ``system``.

    ``J = T - w_o . H + V_g + U`` (see the module notes): conserved by the undamped motion
    on a circular orbit, non-increasing with tether damping.  Tethers count their strain
    energy only when stretched if ``tension_only``.

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.core.dynamics import EquationsOfMotion
    >>> s = gs.plate_antenna()
    >>> Y = EquationsOfMotion(s).equilibrium_state(gs.equilibrium(s))
    >>> float(jacobi_integral(s, Y)) < 0      # the equilibrium is a minimum-energy state
    True
    """
    from ..core.dynamics import SystemArrays, system_inertia

    a = SystemArrays.from_system(system)
    Y = np.asarray(Y, dtype=float)
    n = float(a.rate)
    mu = a.reduced_masses
    w = Y[..., 0:3]
    pd = Y[..., 3:9].reshape(*Y.shape[:-1], 2, 3)
    p = Y[..., 12:18].reshape(*Y.shape[:-1], 2, 3)
    C = dcm_123(Y[..., 9:12])
    o2, o3 = C[..., :, 1], C[..., :, 2]
    v = pd + np.cross(w[..., None, :], p)  # inertial velocity of P_i relative to R, in F_R
    kinetic = 0.5 * np.einsum("...i,ij,...j->...", w, a.body_inertia, w) + 0.5 * np.einsum(
        "ij,...ik,...jk->...", mu, v, v
    )
    inertia = system_inertia(a, p)
    H = np.einsum("...ij,...j->...i", inertia, w) + np.einsum(
        "ij,...ijk->...k", mu, np.cross(p[..., :, None, :], pd[..., None, :, :])
    )
    # w_o = -w_c o2 (Eq. 31), so -w_o . H = w_c o2 . H
    rot = n * np.einsum("...i,...i->...", o2, H)
    op = np.einsum("...i,...ki->...k", o3, p)
    pp = np.einsum("...ki,...li->...kl", p, p)
    tidal = 0.5 * n * n * (
        3.0 * np.einsum("...i,ij,...j->...", o3, a.body_inertia, o3)
        + np.einsum("kl,...kl->...", mu, pp - 3.0 * op[..., :, None] * op[..., None, :])
    )
    x = p[..., a.tether_mass, :] - a.attach
    stretch = np.sqrt(np.sum(x * x, -1)) - a.length
    if tension_only:
        stretch = np.maximum(stretch, 0.0)
    strain = 0.5 * np.sum(a.k * stretch**2, -1)
    if a.has_pp:
        xp = p[..., 1, :] - p[..., 0, :]
        sp = np.sqrt(np.sum(xp * xp, -1)) - a.pp_length
        if tension_only:
            sp = np.maximum(sp, 0.0)
        strain = strain + 0.5 * a.pp_k * sp**2
    return kinetic + rot + tidal + strain


# --------------------------------------------------------------------------------------
# simulate()
# --------------------------------------------------------------------------------------
@dataclass
class SimulationResult:
    """The motion computed by :func:`simulate`.

    Attributes
    ----------
    system : TetheredSystem
    t : ndarray (N,)
        Time [s] (t = 0 at periapsis on an eccentric orbit).
    Y : ndarray (N, 18)
        States ``(w_R, p1', p2', theta, p1, p2)`` (see :mod:`gyricstab.core.dynamics`).
    q, qdot : ndarray (N, 9)
        Coordinates ``theta1`` to ``p2_z`` [rad, m] and their rates [rad/s, m/s].
    tensions : ndarray (N, n_tethers)
        Tether tensions [N], in the order of ``system.tethers``.
    tether_names : tuple of str
    slack_intervals : dict
        For each tether that went slack, a list of ``(t_slack, t_taut)`` [s]; ``t_taut`` is
        ``None`` if it was still slack at the end.
    transitions : list of (float, str, str)
        Every located slack/taut switch: ``(t [s], tether, "slack" | "taut")``.
    jacobi : ndarray (N,)
        Jacobi integral [J] (NaN on an eccentric orbit, where it is not an integral).
    equilibrium : Equilibrium
    initial_perturbation : ndarray (18,)
        The perturbation (dq, dq') added to the equilibrium at t = 0.
    nfev, njev : int
        Right-hand-side and Jacobian evaluations.
    wall_time : float
        Seconds spent integrating.
    method : str

    Examples
    --------
    >>> import gyricstab as gs
    >>> res = gs.simulate(gs.plate_antenna(), orbits=0.25, initial={"theta2": 1e-3},
    ...                   samples_per_orbit=20)
    >>> res
    SimulationResult('plate antenna', 0.25 orbits, 6 samples, 0 slack interval(s), method=Radau)
    >>> res.q.shape, res.perturbation().shape, float(res.state("theta2")[0])
    ((6, 9), (6, 18), 0.001)
    >>> res.to_pandas().columns[:3].tolist()
    ['time_s', 'orbits', 'theta1']
    """

    system: object
    t: np.ndarray
    Y: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tensions: np.ndarray
    tether_names: tuple[str, ...]
    slack_intervals: dict
    transitions: list
    jacobi: np.ndarray
    equilibrium: object
    initial_perturbation: np.ndarray
    nfev: int = 0
    njev: int = 0
    wall_time: float = 0.0
    method: str = "Radau"
    meta: dict = field(default_factory=dict)

    @property
    def orbit_rate(self) -> float:
        """w_c [rad/s]."""
        return self.system.orbit.mean_motion

    @property
    def orbits(self) -> np.ndarray:
        """Time in orbits (t w_c / 2 pi)."""
        return self.t * self.orbit_rate / (2.0 * math.pi)

    @property
    def euler(self) -> np.ndarray:
        """1-2-3 Euler angles theta1..3 of F_R relative to F_O [rad], (N, 3)."""
        return self.q[:, 0:3]

    def state(self, name: str) -> np.ndarray:
        """One coordinate or rate by its name (``"theta2"``, ``"p1_x_dot"``, ...).

        Positions are absolute (equilibrium included); see :meth:`perturbation`.
        """
        try:
            k = STATE_NAMES.index(name)
        except ValueError:
            raise ParameterError("name", name, f"one of {', '.join(STATE_NAMES)}") from None
        return self.q[:, k] if k < 9 else self.qdot[:, k - 9]

    def perturbation(self) -> np.ndarray:
        """(N, 18) departure (dq, dq') from the equilibrium."""
        q0 = np.concatenate([np.zeros(3), self.equilibrium.p1, self.equilibrium.p2])
        return np.concatenate([self.q - q0, self.qdot], 1)

    def tension(self, name: str) -> np.ndarray:
        """Tension history [N] of the tether called ``name``."""
        try:
            return self.tensions[:, self.tether_names.index(name)]
        except ValueError:
            raise ParameterError("tether", name, f"one of {', '.join(self.tether_names)}") \
                from None

    def to_pandas(self):
        """The history as a DataFrame, one row per sample.

        Columns ``time_s``, ``orbits``, the coordinates ``theta1`` to ``p2_z``, their rates
        ``theta1_dot`` to ``p2_z_dot``, ``tension_<tether>`` for each tether and ``jacobi``
        (SI units: s, rad, m, rad/s, m/s, N, J).
        """
        import pandas as pd

        data = {"time_s": self.t, "orbits": self.orbits}
        for k, name in enumerate(COORDINATES):
            data[name] = self.q[:, k]
        for k, name in enumerate(COORDINATES):
            data[f"{name}_dot"] = self.qdot[:, k]
        for k, name in enumerate(self.tether_names):
            data[f"tension_{name}"] = self.tensions[:, k]
        data["jacobi"] = self.jacobi
        return pd.DataFrame(data)

    def to_csv(self, path) -> None:
        """Write :meth:`to_pandas` to a CSV file."""
        self.to_pandas().to_csv(path, index=False)

    def plot(self, fig=None, ax=None):
        """Attitude angles, end-mass offsets and tensions against time in orbits.

        Parameters
        ----------
        fig : matplotlib Figure, optional
            Drawn into (three stacked axes are added) unless ``ax`` is given.
        ax : sequence of 3 Axes, optional

        Returns
        -------
        ndarray of Axes (3,)
        """
        if ax is None:
            if fig is None:
                import matplotlib.pyplot as plt

                fig = plt.figure(figsize=(10.0, 8.0), layout="constrained")
            ax = fig.subplots(3, 1, sharex=True)
        ax = np.asarray(ax).ravel()
        x = self.orbits
        for k, name in enumerate(("theta1 (roll)", "theta2 (pitch)", "theta3 (yaw)")):
            ax[0].plot(x, np.degrees(self.q[:, k]), label=name)
        ax[0].set_ylabel("attitude [deg]")
        d = self.perturbation()
        for k, name in enumerate(COORDINATES[3:]):
            ax[1].plot(x, d[:, 3 + k], label=name)
        ax[1].set_ylabel("end-mass offset [m]\n(from equilibrium)")
        for k, name in enumerate(self.tether_names):
            ax[2].plot(x, self.tensions[:, k], label=name, lw=0.8)
        ax[2].set_ylabel("tension [N]")
        ax[2].set_xlabel("time [orbits]")
        for a in ax:
            a.grid(True, alpha=0.3)
        # legends beside the axes, never over the curves
        out = dict(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0),
                   borderaxespad=0.0)
        ax[0].legend(**out)
        ax[1].legend(ncol=2, **out)
        if len(self.tether_names) <= 12:
            ax[2].legend(ncol=2 if len(self.tether_names) > 6 else 1, **out)
        return ax

    def __repr__(self) -> str:
        nslack = sum(len(v) for v in self.slack_intervals.values())
        return (f"SimulationResult({self.system.name!r}, {self.orbits[-1]:.4g} orbits, "
                f"{len(self.t)} samples, {nslack} slack interval(s), method={self.method})")


def _default_atol(rtol: float, n: float, L: float) -> np.ndarray:
    return rtol * np.concatenate([[n] * 3, [n * L] * 6, [1.0] * 3, [L] * 6])


def _perturbation_from(initial, mode, amplitude, system, lin, rate) -> np.ndarray:
    x0 = np.zeros(18)
    if mode is not None:
        modes = linear_modes(system, lin)
        if not isinstance(mode, int | np.integer) or not 0 <= mode < len(modes):
            raise ParameterError("mode", mode, f"an index 0..{len(modes) - 1} into the "
                                 "linear eigenvalues")
        if amplitude is None or not (math.isfinite(amplitude) and amplitude > 0):
            raise ParameterError("amplitude", amplitude, "a positive number [rad or m] with "
                                 "'mode'")
        x0 += _mode_state(modes[mode], float(amplitude), rate)
    if initial:
        for name, value in dict(initial).items():
            if name not in STATE_NAMES:
                raise ParameterError(f"initial[{name!r}]", value,
                                     f"a coordinate name among {', '.join(STATE_NAMES)}")
            try:
                val = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"initial[{name!r}]", value, "a number") from None
            if not math.isfinite(val):
                raise ParameterError(f"initial[{name!r}]", value, "a finite number")
            x0[STATE_NAMES.index(name)] += val
    return x0


def simulate(
    system,
    duration: float | None = None,
    orbits: float | None = None,
    initial: dict | None = None,
    mode: int | None = None,
    amplitude: float | None = None,
    method: str = "Radau",
    rtol: float = 1e-9,
    atol=None,
    max_step: float | None = None,
    t_eval=None,
    samples_per_orbit: int = 200,
    tension_only: bool = True,
    jacobian: str = "analytic",
    euler_limit: float = math.radians(89.0),
    max_switches: int = 10000,
) -> SimulationResult:
    """Integrate the nonlinear equations of motion (Eq. 39) from a perturbed equilibrium.

    Parameters
    ----------
    system : TetheredSystem
        Its orbit may be eccentric (t = 0 at periapsis); the starting state is then the
        circular-orbit equilibrium with the attitude rate it implies there.
    duration : float, optional
        Time span [s].  Give ``duration`` or ``orbits``.
    orbits : float, optional
        Time span in orbits (2 pi / w_c each).
    initial : dict, optional
        Perturbation by coordinate name: ``theta1 .. theta3`` [rad], ``p1_x .. p2_z`` [m]
        and the rates ``theta1_dot .. p2_z_dot`` [rad/s, m/s] (Euler-angle rates, end-mass
        rates seen in F_R).  Added to the equilibrium.
    mode, amplitude : int, float, optional
        Also start along the linear mode ``mode`` (index into the eigenvalues of
        :func:`gyricstab.analysis.linearize.linearize`, see :func:`linear_modes`): the real part of
        the eigenvector, scaled so that its dominant coordinate (an attitude angle for an
        attitude mode, else an end-mass coordinate) equals ``amplitude`` [rad or m].  For a
        drift (defective zero eigenvalue) the generalized eigenvector, scaled so that the
        dominant coordinate drifts by ``amplitude`` per radian of orbit.
    method : str
        A :func:`scipy.integrate.solve_ivp` method; ``"Radau"`` or ``"BDF"`` (implicit) for
        realistic (stiff) tethers.
    rtol : float
        Relative tolerance.
    atol : float or array (18,), optional
        Absolute tolerance on Y; by default ``rtol`` times the natural scale of each
        component (module notes).
    max_step : float, optional
        Largest step [s].
    t_eval : array, optional
        Output times [s]; else ``samples_per_orbit`` evenly spaced samples per orbit.
    samples_per_orbit : int
    tension_only : bool
        Tension-only tethers that go slack (default); ``False``: two-sided springs.
    jacobian : {"analytic", "fd"}
        The analytic Jacobian, or solve_ivp's finite differences (for comparisons).
    euler_limit : float
        Stop (:class:`~gyricstab.errors.SimulationError`) when ``|theta2|`` reaches it [rad].
    max_switches : int
        Most slack/taut transitions allowed (guards against chattering).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        A bad argument (unknown coordinate name, non-positive duration, ...).
    SimulationError
        The solver failed, or the Euler angles reached their singularity; the message says
        when, the partial motion is in the error's ``result`` attribute.

    Examples
    --------
    >>> import gyricstab as gs
    >>> res = simulate(gs.plate_antenna(), orbits=0.25, initial={"theta1": 1e-3},
    ...                samples_per_orbit=20)
    >>> len(res.t), res.slack_intervals
    (6, {})
    """
    if method not in _METHODS:
        raise ParameterError("method", method, f"one of {', '.join(_METHODS)}")
    if jacobian not in ("analytic", "fd"):
        raise ParameterError("jacobian", jacobian, "'analytic' or 'fd'")
    if not (isinstance(rtol, int | float) and rtol > 0):
        raise ParameterError("rtol", rtol, "a positive number")
    n = system.orbit.mean_motion
    period = 2.0 * math.pi / n
    if (duration is None) == (orbits is None):
        raise ParameterError("duration", {"duration": duration, "orbits": orbits},
                             "exactly one of 'duration' [s] or 'orbits'")
    if orbits is not None:
        if not (isinstance(orbits, int | float) and math.isfinite(orbits) and orbits > 0):
            raise ParameterError("orbits", orbits, "a positive number of orbits")
        duration = float(orbits) * period
    if not (isinstance(duration, int | float) and math.isfinite(duration) and duration > 0):
        raise ParameterError("duration", duration, "a positive time span [s]")
    duration = float(duration)
    if not (isinstance(samples_per_orbit, int) and samples_per_orbit >= 1):
        raise ParameterError("samples_per_orbit", samples_per_orbit, "a positive integer")

    eq = solve_equilibrium(system)
    lin = linearize(system, eq) if mode is not None else None
    model = _Model(system, tension_only=tension_only)
    x0 = _perturbation_from(initial, mode, amplitude, system, lin, n)
    q0 = np.concatenate([np.zeros(3), eq.p1, eq.p2]) + x0[0:9]
    if abs(q0[1]) >= euler_limit:
        raise ParameterError("initial['theta2']", q0[1],
                             f"|theta2| < {math.degrees(euler_limit):.4g} deg (Euler limit)")
    nu_dot0 = model.orbit(0.0)[0]
    y0 = _state_from_q(q0, x0[9:18], nu_dot0)

    L = float(np.abs(eq.positions).max())
    if atol is None:
        atol = _default_atol(rtol, n, L)
    else:
        atol = np.asarray(atol, dtype=float)
        if atol.shape not in ((), (18,)) or not np.all(atol > 0):
            raise ParameterError("atol", atol, "a positive number or 18 positive numbers")
    if t_eval is None:
        count = max(2, math.ceil(duration / period * samples_per_orbit) + 1)
        t_eval = np.linspace(0.0, duration, count)
    else:
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1 or t_eval.size == 0 or np.any(np.diff(t_eval) <= 0) \
                or t_eval[0] < 0 or t_eval[-1] > duration:
            got = (t_eval.tolist() if t_eval.size <= 6 else
                   f"{t_eval.size} times from {t_eval.flat[0]} to {t_eval.flat[-1]} s")
            raise ParameterError("t_eval", got, f"increasing times within [0, {duration}] s")
    options = {"rtol": rtol, "atol": atol}
    if max_step is not None:
        if not max_step > 0:
            raise ParameterError("max_step", max_step, "a positive time [s]")
        options["max_step"] = max_step

    n_t = model.n_tethers
    names_internal = model.arrays.names
    if tension_only:
        active = [T > 0.0 for T in model.smooth_tensions(y0)]
    else:
        active = [True] * n_t
    tension_scale = float(np.max(np.abs(eq.tensions))) if eq.tensions.size else 0.0
    events = []
    if tension_only:
        for j in range(n_t):
            ev = model.tension_event(j)
            ev.terminal = True
            events.append(ev)
    cos_limit = math.cos(euler_limit)

    def euler_event(t, y):
        return math.cos(y[10]) - cos_limit

    euler_event.terminal = True
    euler_event.direction = -1.0
    events.append(euler_event)

    slack_start = {names_internal[j]: 0.0 for j in range(n_t) if not active[j]}
    slack_intervals: dict = {}
    transitions = []
    t_out, y_out = [], []
    t_now, y_now = 0.0, y0
    last_recorded = -math.inf
    start = time.perf_counter()
    failure = None
    while True:
        for j in range(n_t if tension_only else 0):
            # a taut tether goes slack when its tension falls through zero, and back
            events[j].direction = -1.0 if active[j] else 1.0
        flags = tuple(active)

        def fun(t, y, flags=flags):
            return model.f(t, y, flags)

        jac = (lambda t, y, flags=flags: model.jac(t, y, flags)) if jacobian == "analytic" \
            else None
        seg_eval = t_eval[(t_eval >= t_now) & (t_eval <= duration)]
        kwargs = dict(options)
        if method in _IMPLICIT or method == "LSODA":
            if jac is not None:
                kwargs["jac"] = jac
        from scipy.integrate import solve_ivp  # imported here: keeps `import gyricstab` light

        sol = solve_ivp(fun, (t_now, duration), y_now, method=method, t_eval=seg_eval,
                        events=events, **kwargs)
        sol_t = np.asarray(sol.t, dtype=float).reshape(-1)
        sol_y = np.asarray(sol.y, dtype=float).reshape(18, -1)
        keep = sol_t > last_recorded
        t_out.append(sol_t[keep])
        y_out.append(sol_y[:, keep].T)
        sol.t = sol_t
        if keep.any():
            last_recorded = float(sol_t[keep][-1])
        if sol.status == -1:
            failure = (f"the solver failed at t = {sol.t[-1] if sol.t.size else t_now:.6g} s "
                       f"({(sol.t[-1] if sol.t.size else t_now) / period:.4g} orbits): "
                       f"{sol.message}")
            break
        if sol.status == 0:
            break
        # the earliest terminal event ended the segment
        fired = [(te[-1], j) for j, te in enumerate(sol.t_events) if te.size]
        t_ev = min(te for te, _ in fired)
        y_ev = next(ye[-1] for (te, j), ye in
                    zip(fired, [sol.y_events[j] for _, j in fired], strict=True) if te == t_ev)
        hits = [j for te, j in fired if te == t_ev]
        if len(events) - 1 in hits:
            failure = (f"theta2 reached {math.degrees(euler_limit):.4g} deg at t = {t_ev:.6g} s "
                       f"({t_ev / period:.4g} orbits): the 1-2-3 Euler angles are singular "
                       "at theta2 = +-90 deg (the motion is no longer a small libration)")
            t_now = t_ev
            break
        # The tethers whose event fired switch.  Another tether whose tension is within
        # rounding of zero here (a mirror image crossing at the same instant) switches if
        # its tension is moving the way its own event looks for: deciding on the bare sign
        # of a rounding error lets two such tethers flip each other back and forth at the
        # same instant forever, and ignoring them leaves one pushing until its event, which
        # never fires because it starts on the far side of zero.
        T_ev = model.smooth_tensions(y_ev)
        noise = 1e-9 * (max(abs(x) for x in T_ev) + tension_scale)
        near = [j for j in range(n_t) if j not in hits and abs(T_ev[j]) <= noise]
        if near:
            # which way the tensions at zero are going: a central difference along f
            h = 1e-9 * period
            f_ev = model.f(t_ev, y_ev, flags)
            T_up = model.smooth_tensions(y_ev + h * f_ev)
            T_dn = model.smooth_tensions(y_ev - h * f_ev)
        switch = []
        for j in range(n_t):
            if j in hits:
                switch.append(j)
            elif j in near:  # crossing zero now, in the direction of its own event?
                rate = T_up[j] - T_dn[j]
                if (active[j] and rate < 0.0) or (not active[j] and rate > 0.0):
                    switch.append(j)
            elif (T_ev[j] > 0.0) != active[j]:
                switch.append(j)
        for j in switch:
            name = names_internal[j]
            active[j] = not active[j]
            if active[j]:
                slack_intervals.setdefault(name, []).append((slack_start.pop(name), t_ev))
                transitions.append((t_ev, name, "taut"))
            else:
                slack_start[name] = t_ev
                transitions.append((t_ev, name, "slack"))
        if len(transitions) > max_switches:
            failure = (f"more than {max_switches} slack/taut transitions by t = {t_ev:.6g} s "
                       f"({t_ev / period:.4g} orbits): the tethers chatter")
            break
        t_now, y_now = t_ev, y_ev
        if t_now >= duration:
            break
    wall = time.perf_counter() - start
    for name, t0 in slack_start.items():
        slack_intervals.setdefault(name, []).append((t0, None))
    transitions.sort()
    t_all = np.concatenate(t_out) if t_out else np.zeros(0)
    Y_all = np.concatenate(y_out) if y_out else np.zeros((0, 18))
    result = _make_result(system, model, eq, t_all, Y_all, x0, slack_intervals, transitions,
                          wall, method)
    if failure is not None:
        err = SimulationError(failure)
        err.result = result
        raise err
    return result


def _make_result(system, model, eq, t, Y, x0, slack_intervals, transitions, wall, method):
    if model.e == 0.0:
        nu_dot = np.full(t.shape, model.n)
        jac_int = jacobi_integral(system, Y, model.tension_only) if len(t) else np.zeros(0)
    else:
        nu_dot = np.array([model.eom.orbit_state(ti)[1] for ti in t])
        jac_int = np.full(t.shape, np.nan)
    q, qdot = _q_from_states(Y, nu_dot) if len(t) else (np.zeros((0, 9)), np.zeros((0, 9)))
    from ..core.dynamics import tether_forces

    _, ten = tether_forces(model.arrays, Y[:, 12:18].reshape(-1, 2, 3),
                           Y[:, 3:9].reshape(-1, 2, 3), model.tension_only)
    tens = np.empty_like(ten)
    tens[:, list(model.arrays.order)] = ten
    names = tuple(tt.name for tt in system.tethers)
    order = list(model.arrays.order)
    slack = {model.arrays.names[order.index(i)]: slack_intervals[model.arrays.names[
        order.index(i)]] for i in range(len(names))
        if model.arrays.names[order.index(i)] in slack_intervals}
    return SimulationResult(
        system=system, t=t, Y=Y, q=q, qdot=qdot, tensions=tens, tether_names=names,
        slack_intervals=slack, transitions=transitions, jacobi=jac_int, equilibrium=eq,
        initial_perturbation=x0, nfev=model.nfev, njev=model.njev, wall_time=wall,
        method=method,
    )


# --------------------------------------------------------------------------------------
# confirm(): linear against nonlinear
# --------------------------------------------------------------------------------------
def _fit_oscillation(t, Y, real: bool):
    """Fit ``y_k = e^(s t) (A_k cos w t + B_k sin w t) + C_k`` (or ``A_k e^(s t) + C_k``)
    jointly to the columns of Y; return (s, w) [rad/s] and the relative rms residual.

    The starting guess comes from the data (zero crossings and the envelope of the dominant
    column), not from the linear model.
    """
    t = np.asarray(t, dtype=float)
    scale = np.abs(Y).max()
    Y = Y / scale
    k = int(np.argmax(np.abs(Y).max(0)))
    y = Y[:, k] - Y[:, k].mean()
    q = len(t) // 4
    rms0 = math.sqrt(np.mean(y[:q] ** 2)) or 1e-300
    rms1 = math.sqrt(np.mean(y[-q:] ** 2)) or 1e-300
    s0 = math.log(rms1 / rms0) / (t[-q // 2] - t[q // 2])
    tau = t - t[0]

    def basis(params):
        s = params[0]
        e = np.exp(s * tau)
        if real:
            return np.stack([e, np.ones_like(tau)], 1)
        w = params[1]
        return np.stack([e * np.cos(w * tau), e * np.sin(w * tau), np.ones_like(tau)], 1)

    def residual(params):
        B = basis(params)
        coef, *_ = np.linalg.lstsq(B, Y, rcond=None)
        return (B @ coef - Y).ravel()

    if real:
        guesses = [np.array([s0])]
    else:
        sign = np.signbit(y)
        crossings = np.flatnonzero(sign[1:] != sign[:-1])
        if crossings.size >= 2:
            w0 = math.pi * (crossings.size - 1) / (t[crossings[-1]] - t[crossings[0]])
        else:
            w0 = math.pi / (t[-1] - t[0])
        guesses = [np.array([s0, w0 * f]) for f in (1.0, 0.97, 1.03)]
    from scipy.optimize import least_squares

    best = None
    for g in guesses:
        sol = least_squares(residual, g, x_scale=np.full(g.shape, 1.0 / (t[-1] - t[0])),
                            xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
    rel = math.sqrt(2.0 * best.cost / Y.size) / math.sqrt(np.mean(Y**2))
    s = float(best.x[0])
    w = 0.0 if real else abs(float(best.x[1]))
    return s, w, rel


@dataclass
class ConfirmReport:
    """Linear eigenvalues against the nonlinear simulation, mode by mode (:func:`confirm`).

    Attributes
    ----------
    rows : list of dict
        One per mode: ``mode, label, linear_freq, linear_real, nonlinear_freq,
        nonlinear_real, freq_rel_diff, real_rel_diff, linear_drift, nonlinear_drift,
        drift_rel_diff, fit_residual, agree`` (rates in rad/s; the ``*_per_wc`` columns of
        :meth:`to_pandas` divide them by w_c).
    orbit_rate : float
        w_c [rad/s].
    amplitude : float
    linear_verdict : str
        The verdict of :func:`gyricstab.assess` on the linear model
        (``"asymptotically_stable"``, ``"stable"``, ``"drift"`` or ``"unstable"``).

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = gs.confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> rep.agree, rep.linear_verdict
    (True, 'asymptotically_stable')
    >>> rep.to_pandas()[["label", "agree"]].values.tolist()
    [['yaw', True], ['pitch', True], ['roll', True]]
    >>> rep.verdict.split(":")[0]
    'CONFIRMED'
    """

    rows: list
    orbit_rate: float
    amplitude: float
    linear_verdict: str
    system_name: str = ""
    results: list = field(default_factory=list, repr=False)

    @property
    def agree(self) -> bool:
        """Whether every resolved mode agrees (and at least one was resolved)."""
        done = [r for r in self.rows if r["resolved"]]
        return bool(done) and all(r["agree"] for r in done)

    @property
    def verdict(self) -> str:
        """One line: does the nonlinear model confirm the linear verdict?"""
        if not self.rows:
            return "nothing to confirm: no mode selected"
        osc = [r for r in self.rows if not math.isnan(r["freq_rel_diff"])]
        rate = [r for r in self.rows if not math.isnan(r["real_rel_diff"])]
        parts = []
        if osc:
            parts.append(f"largest frequency difference "
                         f"{100 * max(r['freq_rel_diff'] for r in osc):.3g} %")
        if rate:
            parts.append(f"largest real-part difference "
                         f"{100 * max(r['real_rel_diff'] for r in rate):.3g} %")
        drift = [r for r in self.rows if not math.isnan(r["drift_rel_diff"])]
        if drift:
            parts.append(f"drift rate within "
                         f"{100 * max(r['drift_rel_diff'] for r in drift):.3g} %")
        detail = ", ".join(parts)
        skipped = [r for r in self.rows if not r["resolved"]]
        if skipped:
            detail += (f"; {len(skipped)} mode(s) not resolved: swamped by a faster-growing "
                       "mode within a period")
        if self.agree:
            done = len(self.rows) - len(skipped)
            return (f"CONFIRMED: the nonlinear simulation agrees with the linear model on "
                    f"{'all ' if not skipped else ''}{done} mode(s) ({detail}); "
                    f"linear verdict: {self.linear_verdict}")
        bad = ", ".join(f"{r['mode']} ({r['label']})" for r in self.rows
                        if r["resolved"] and not r["agree"]) or "none resolved"
        return (f"NOT CONFIRMED: mode(s) {bad} differ ({detail}); linear verdict: "
                f"{self.linear_verdict}")

    def to_pandas(self):
        """The table as a DataFrame (rates in rad/s and in units of w_c)."""
        import pandas as pd

        df = pd.DataFrame(self.rows)
        for col in ("linear_freq", "linear_real", "nonlinear_freq", "nonlinear_real"):
            df[f"{col}_per_wc"] = df[col] / self.orbit_rate
        return df

    def __str__(self) -> str:
        n = self.orbit_rate
        head = (f"{'mode':>4}  {'label':<10} {'lin freq':>10} {'lin real':>11} "
                f"{'nl freq':>10} {'nl real':>11} {'d freq':>8} {'d real':>8}  agree")
        lines = [f"linear vs nonlinear ({self.system_name}; rates in units of w_c = "
                 f"{n:.6g} rad/s; amplitude {self.amplitude:g})", head]

        def pct(x):
            return "    -   " if math.isnan(x) else f"{100 * x:7.3g}%"

        for r in self.rows:
            if not r["resolved"]:
                lines.append(
                    f"{r['mode']:>4}  {r['label']:<10} {r['linear_freq'] / n:>10.6g} "
                    f"{r['linear_real'] / n:>11.4e}   not resolved within "
                    f"{r['span_orbits']:.3g} orbits (a faster-growing mode takes over)")
                continue
            if not math.isnan(r["linear_drift"]):
                lines.append(
                    f"{r['mode']:>4}  {r['label']:<10} drift {r['linear_drift'] / n:>10.5g}"
                    f"{'':>7}-> {r['nonlinear_drift'] / n:>10.5g} (rad per rad of orbit)"
                    f"{'':>3}{pct(r['drift_rel_diff'])}  {_yes(r['agree'])}")
                continue
            lines.append(
                f"{r['mode']:>4}  {r['label']:<10} {r['linear_freq'] / n:>10.6g} "
                f"{r['linear_real'] / n:>11.4e} {r['nonlinear_freq'] / n:>10.6g} "
                f"{r['nonlinear_real'] / n:>11.4e} {pct(r['freq_rel_diff'])} "
                f"{pct(r['real_rel_diff'])}  {_yes(r['agree'])}")
        lines.append("(d freq = |nl - lin| / lin freq; d real = |nl - lin| / max(|lin real|, "
                     "1e-3 |lambda|))")
        lines.append(self.verdict)
        return "\n".join(lines)


def _yes(flag) -> str:
    return "-" if flag is None else ("yes" if flag else "NO")


def confirm(
    system,
    amplitude: float = 1e-4,
    orbits: float | None = None,
    modes: str = "attitude",
    periods: float = 10.0,
    growth: float = 100.0,
    freq_tol: float = 0.01,
    rate_tol: float = 0.02,
    rtol: float = 1e-10,
    method: str = "Radau",
) -> ConfirmReport:
    """Start the nonlinear simulation along each linear mode and compare its response.

    For each mode (one of each complex-conjugate pair) the simulation starts along the
    mode with the given amplitude (see :func:`simulate`), and the departure from equilibrium
    is fitted: a damped sinusoid ``e^(s t)(A cos w t + B sin w t) + C`` for a complex
    eigenvalue, an exponential ``A e^(s t) + C`` for a real one, a straight line for a drift
    (defective zero eigenvalue; the linear model predicts the drift rate).

    Parameters
    ----------
    system : TetheredSystem
    amplitude : float
        Starting size of the mode's dominant coordinate [rad for attitude modes, m else].
    orbits : float, optional
        Simulated span per mode; by default ``periods`` periods of an oscillation, or until
        a growing mode has grown ``growth``-fold (a decaying one decayed 1000-fold), or one
        orbit for a drift.
    modes : {"attitude", "all"}
        The attitude modes only, or every mode.
    periods, growth : float
        See ``orbits``.
    freq_tol, rate_tol : float
        Agreement: frequencies within ``freq_tol`` relative; real parts (and drift rates)
        within ``rate_tol`` relative, or within ``1e-3 |lambda|`` when the real part is
        smaller than that (a real part that small is not resolved by a fit over a few
        periods).
    rtol : float
        Integration tolerance.
    method : str

    Returns
    -------
    ConfirmReport

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = confirm(gs.plate_antenna(length=120.0, width=80.0), periods=4)
    >>> [r["label"] for r in rep.rows]
    ['yaw', 'pitch', 'roll']
    >>> rep.agree
    True
    """
    if modes not in ("attitude", "all"):
        raise ParameterError("modes", modes, "'attitude' or 'all'")
    if not (isinstance(amplitude, int | float) and amplitude > 0):
        raise ParameterError("amplitude", amplitude, "a positive number")
    n = system.orbit.mean_motion
    period = 2.0 * math.pi / n
    lin = linearize(system)
    all_modes = linear_modes(system, lin)
    lam = np.array([m.eigenvalue for m in all_modes])
    has_drift = any(m.is_drift for m in all_modes)
    chosen = []
    for m in all_modes:
        if m.eigenvalue.imag < 0 or (modes == "attitude" and not m.is_attitude):
            continue
        if abs(m.eigenvalue) < 1e-7 * n and not m.is_drift and has_drift:
            continue  # the other half of the drift's Jordan chain
        chosen.append(m)
    rows, results = [], []
    nan = float("nan")
    s_max = float(lam.real.max())
    for m in chosen:
        s_lin, w_lin = m.eigenvalue.real, abs(m.eigenvalue.imag)
        size = abs(m.eigenvalue)
        zero = size < 1e-7 * n
        if orbits is not None:
            T = float(orbits) * period
        elif m.is_drift or zero:
            T = period
        else:
            spans = []
            if w_lin > 0:
                spans.append(periods * 2.0 * math.pi / w_lin)
            if s_lin > 0:
                spans.append(math.log(growth) / s_lin)
            elif s_lin < 0:
                spans.append(math.log(1e3) / -s_lin)
            T = min(spans)
        # a faster-growing (or slower-decaying) mode, excited at second order in the
        # amplitude, must stay below 1 % of this one: e^((s_max - s) T) amplitude <= 0.01
        gap = s_max - s_lin
        if orbits is None and gap > 1e-9 * n and amplitude < 0.01:
            T = min(T, math.log(0.01 / amplitude) / gap)
        per_period = 2.0 * math.pi / w_lin if w_lin > 0 else T
        samples = int(max(400, 40 * T / per_period))
        res = simulate(system, duration=T, mode=m.index, amplitude=amplitude, rtol=rtol,
                       method=method, t_eval=np.linspace(0.0, T, samples))
        results.append(res)
        d = res.perturbation()
        cols = slice(0, 3) if m.is_attitude else slice(3, 9)
        Yd = d[:, cols]
        row = {"mode": m.index, "label": m.label, "linear_freq": w_lin, "linear_real": s_lin,
               "nonlinear_freq": nan, "nonlinear_real": nan, "freq_rel_diff": nan,
               "real_rel_diff": nan, "linear_drift": nan, "nonlinear_drift": nan,
               "drift_rel_diff": nan, "fit_residual": nan, "span_orbits": T / period,
               "resolved": True}
        if m.is_drift or zero:
            v = m.drift_vector if m.is_drift else m.vector
            k = cols.start + int(np.argmax(np.abs(v[cols])))
            y = d[:, k]
            # fit y = a + b t + c t^2: the drift rate b, and how straight it is
            tau = res.t / T
            coef = np.polynomial.polynomial.polyfit(tau, y, 2)
            predicted = amplitude * n if m.is_drift else 0.0
            measured = coef[1] / T
            curvature = abs(coef[2]) / max(abs(coef[1]), 1e-300)
            row.update(linear_drift=predicted, nonlinear_drift=measured,
                       fit_residual=curvature)
            ref = abs(predicted) if predicted else amplitude * n
            row["drift_rel_diff"] = abs(measured - predicted) / ref
            row["agree"] = bool(row["drift_rel_diff"] <= rate_tol and curvature <= rate_tol)
        elif w_lin > 1e-7 * n and T * w_lin < 2.0 * math.pi:
            # less than one period before a faster-growing mode swamps it: not resolvable
            row["resolved"] = False
            row["agree"] = None
        else:
            s_nl, w_nl, resid = _fit_oscillation(res.t, Yd, real=(w_lin < 1e-7 * n))
            floor = 1e-3 * size
            row.update(nonlinear_freq=w_nl, nonlinear_real=s_nl, fit_residual=resid)
            row["freq_rel_diff"] = abs(w_nl - w_lin) / w_lin if w_lin > 0 else nan
            row["real_rel_diff"] = abs(s_nl - s_lin) / max(abs(s_lin), floor)
            ok_f = w_lin == 0.0 or row["freq_rel_diff"] <= freq_tol
            row["agree"] = bool(ok_f and row["real_rel_diff"] <= rate_tol)
        rows.append(row)
    return ConfirmReport(rows=rows, orbit_rate=n, amplitude=amplitude,
                         linear_verdict=assess(lin).verdict,
                         system_name=system.name, results=results)


# --------------------------------------------------------------------------------------
# command line: `gyricstab simulate` and `gyricstab confirm` (registered by cli.py)
# --------------------------------------------------------------------------------------
def _parse_perturb(items) -> dict:
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ParameterError("--perturb", item, "NAME=VALUE, e.g. theta1=0.01")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ParameterError(f"--perturb {name.strip()}", value, "a number") from None
    return out


def _run_simulate(args) -> int:
    from ..model.io import load_system

    system = load_system(args.system)
    res = simulate(system, orbits=args.orbits, initial=_parse_perturb(args.perturb),
                   method=args.method, rtol=args.rtol, samples_per_orbit=args.samples)
    print(f"{system.name}: {res.orbits[-1]:.4g} orbits in {res.wall_time:.3g} s "
          f"({res.nfev} f evals, {res.method})")
    peak = np.degrees(np.abs(res.euler).max(0))
    print(f"  peak |theta1|, |theta2|, |theta3| = {peak[0]:.4g}, {peak[1]:.4g}, "
          f"{peak[2]:.4g} deg; smallest tension {res.tensions.min():.4g} N")
    for name, spans in res.slack_intervals.items():
        text = ", ".join(f"{a / system.orbit.period:.4g}-"
                         f"{'end' if b is None else f'{b / system.orbit.period:.4g}'}"
                         for a, b in spans)
        print(f"  {name} slack (orbits): {text}")
    if args.output:
        res.to_csv(args.output)
        print(f"  wrote {args.output}")
    if args.chart:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(10.0, 8.0), layout="constrained")
        res.plot(fig=fig)
        fig.savefig(args.chart, dpi=120)
        plt.close(fig)
        print(f"  wrote {args.chart}")
    return 0


def _run_confirm(args) -> int:
    from ..model.io import load_system

    system = load_system(args.system)
    rep = confirm(system, amplitude=args.amplitude, orbits=args.orbits, modes=args.modes)
    print(rep)
    return 0 if rep.agree else 1


def add_cli(sub) -> None:
    """Register ``gyricstab simulate`` and ``gyricstab confirm``."""
    p = sub.add_parser("simulate", help="nonlinear simulation from a perturbed equilibrium",
                       description="Integrate the nonlinear equations of motion (Eq. 39) of "
                       "SYSTEM.toml from its equilibrium plus a perturbation.")
    p.add_argument("system", metavar="SYSTEM.toml")
    p.add_argument("--orbits", type=float, default=5.0, help="time span [orbits] (default 5)")
    p.add_argument("--perturb", action="append", metavar="NAME=VALUE",
                   help="perturbation of a coordinate (theta1 [rad], p1_x [m], ...) or rate "
                   "(theta1_dot [rad/s], ...); repeat for several")
    p.add_argument("--method", default="Radau", help="solve_ivp method (default Radau)")
    p.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance")
    p.add_argument("--samples", type=int, default=200, help="output samples per orbit")
    p.add_argument("-o", "--output", metavar="sim.csv", help="write the time history as CSV")
    p.add_argument("--chart", metavar="sim.png", help="save the chart")
    p.set_defaults(func=_run_simulate)
    c = sub.add_parser("confirm", help="linear eigenvalues against the nonlinear simulation",
                       description="Start the nonlinear simulation along each attitude mode "
                       "of SYSTEM.toml and compare the fitted frequency and growth rate with "
                       "the linear eigenvalue (exit 1 if they disagree).")
    c.add_argument("system", metavar="SYSTEM.toml")
    c.add_argument("--amplitude", type=float, default=1e-4, help="mode amplitude [rad]")
    c.add_argument("--orbits", type=float, default=None, help="span per mode [orbits]")
    c.add_argument("--modes", choices=("attitude", "all"), default="attitude")
    c.set_defaults(func=_run_confirm)
