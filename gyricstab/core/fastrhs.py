"""The fast right-hand side ``Y' = f(t, Y)`` of the equations of motion and its analytic Jacobian.

:class:`FastRHS` computes what :class:`~gyricstab.core.dynamics.EquationsOfMotion` computes
(Eq. 39; the state ``Y = (w_R, p1', p2', theta, p1, p2)`` of :mod:`gyricstab.core.dynamics`),
written out on Python floats: for 18 states that is about 25 times faster per call than the
array kernels, which is what a stiff integrator calling it thousands of times an orbit needs.
Its Jacobian ``d f / d Y`` is derived by hand.  The tests hold ``f`` to ``EquationsOfMotion``
(to 1.2e-11 of the largest derivative) and the Jacobian to a complex-step differentiation of
``EquationsOfMotion`` (to 4e-13), on random states of several systems, circular and eccentric.

Tension-only tethers
    The tension law ``T = k (s - l) + d s'`` of a tether of stiffness k, unstrained length l
    and damping d, at span s, is :func:`gyricstab.core.tethers.tension`.  Every method takes
    ``active``, one bool per tether in the internal order of
    :class:`~gyricstab.core.arrays.SystemArrays` (body tethers, then the P1-P2 tether): the
    taut ones pull with ``T``, the others exert no force, so that within one slack/taut
    pattern ``f`` is smooth and the Jacobian exact.
    ``active=None`` applies the tension-only law pointwise (``T > 0``), or the two-sided law
    when ``tension_only`` is off.  :meth:`FastRHS.tensions` and :meth:`FastRHS.tension_event`
    give the integrator the smooth tensions whose zero crossings switch a tether.

Examples
--------
>>> import numpy as np
>>> from gyricstab.analysis.equilibrium import equilibrium
>>> from gyricstab.model.presets import plate_antenna
>>> system = plate_antenna()
>>> rhs = FastRHS(system)
>>> Y = rhs.eom.equilibrium_state(equilibrium(system)) + 1e-3
>>> bool(np.allclose(rhs.f(0.0, Y), rhs.eom(0.0, Y), rtol=0, atol=1e-10))
True
>>> rhs.jac(0.0, Y).shape
(18, 18)
"""

from __future__ import annotations

import math

import numpy as np

from .dynamics import EquationsOfMotion
from .kinematics import skew
from .tethers import tension

__all__ = ["FastRHS"]

_EYE3 = np.eye(3)


def _force_jacobian(x: np.ndarray, xd: np.ndarray, k: float, d: float, T: float):
    """Jacobians of the force ``-T u`` (u = x / s) on a tether's end: d/dx and d/dx'.

    ``T`` is :func:`gyricstab.core.tethers.tension` at (x, x'); its gradient is
    ``dT/dx = k u + (d / s) (1 - u u^T) x'`` and ``dT/dx' = d u``.
    """
    s = math.sqrt(x @ x)
    u = x / s
    P = _EYE3 - np.outer(u, u)
    dT = k * u + (d / s) * (P @ xd)
    return -np.outer(u, dT) - (T / s) * P, -d * np.outer(u, u)


class FastRHS:
    """Fast real-valued ``f(t, Y)`` of Eq. 39 and its analytic Jacobian, for one system.

    The physics is that of :class:`~gyricstab.core.dynamics.EquationsOfMotion` (built here
    and kept as :attr:`eom`: the orbit, eccentric or not, and the mass matrix come from it).

    Parameters
    ----------
    system : TetheredSystem
        The configuration (read through
        :meth:`~gyricstab.core.arrays.SystemArrays.from_system`).
    tension_only : bool
        Tension-only tethers (default); ``False``: two-sided springs.  Applies where a
        method is called with ``active=None``.

    Attributes
    ----------
    eom : EquationsOfMotion
    arrays : SystemArrays
    tension_only : bool
    n_tethers : int
        Tethers in the internal order (body tethers, then the P1-P2 tether).
    nfev, njev : int
        Calls of :meth:`f` and :meth:`jac` so far (the Jacobian's own use of ``f`` is not
        counted).

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.analysis.equilibrium import equilibrium
    >>> from gyricstab.model.presets import plate_antenna
    >>> system = plate_antenna()
    >>> rhs = FastRHS(system)
    >>> Y0 = rhs.eom.equilibrium_state(equilibrium(system))
    >>> bool(np.abs(rhs.f(0.0, Y0)).max() < 1e-9)        # at rest at the equilibrium
    True
    >>> [round(T, 1) for T in rhs.tensions(Y0)[:2]]        # [N], internal order
    [45340.1, 45340.1]
    >>> slack = (False,) + (True,) * (rhs.n_tethers - 1)   # the first tether switched off
    >>> rhs.jac(0.0, Y0, slack).shape
    (18, 18)
    """

    def __init__(self, system, tension_only: bool = True):
        self.eom = EquationsOfMotion(system, tension_only=tension_only)
        a = self.eom.arrays
        self.arrays = a
        self.tension_only = tension_only
        self._n = float(a.rate)
        self._e = float(a.eccentricity)
        mu = a.reduced_masses
        self._mu = mu
        self._mu11, self._mu12, self._mu22 = float(mu[0, 0]), float(mu[0, 1]), float(mu[1, 1])
        mi = np.linalg.inv(mu)
        self._mi11, self._mi12, self._mi22 = float(mi[0, 0]), float(mi[0, 1]), float(mi[1, 1])
        self._mu_inv = mi
        self._IR = a.body_inertia
        self._IR_list = a.body_inertia.tolist()
        self._IRi = np.linalg.inv(a.body_inertia)
        self._IRi_list = self._IRi.tolist()
        # body tethers: (end mass m, index of p_m in Y, of p_m' in Y, attachment, k, l, d)
        self._body = [
            (int(m), 12 + 3 * int(m), 3 + 3 * int(m), *map(float, att), float(k), float(l),
             float(d))
            for m, att, k, l, d in zip(a.tether_mass, a.attach, a.k, a.length, a.d, strict=True)
        ]
        self._has_pp = bool(a.has_pp)
        self._pp = (float(a.pp_k), float(a.pp_length), float(a.pp_d))
        self.n_tethers = a.n_tethers
        self.nfev = 0
        self.njev = 0

    # -- orbit ---------------------------------------------------------------------------
    def orbit(self, t: float) -> tuple[float, float]:
        """``(nu', mu / R^3)`` at time t [s]: the orbit rate and the gravity-gradient factor.

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> FastRHS(plate_antenna()).orbit(5.0)                  # circular, w_c = 1 rad/s
        (1.0, 1.0)
        """
        if self._e == 0.0:
            return self._n, self._n * self._n
        _, nu_dot, _, grav = self.eom.orbit_state(t)
        return nu_dot, grav

    # -- tethers -------------------------------------------------------------------------
    def tensions(self, Y) -> list[float]:
        """The smooth tension ``k (s - l) + d s'`` [N] of every tether (internal order),
        whatever its sign, at state Y (18,).

        Examples
        --------
        >>> import numpy as np
        >>> from gyricstab.analysis.equilibrium import equilibrium
        >>> from gyricstab.model.presets import plate_antenna
        >>> rhs = FastRHS(plate_antenna())
        >>> Y = rhs.eom.equilibrium_state(equilibrium(plate_antenna()))
        >>> Y[14] -= 5.0                                      # P1 5 m closer to the body
        >>> bool(min(rhs.tensions(Y)) < 0)                    # its tethers would push
        True
        """
        Y = Y.tolist() if isinstance(Y, np.ndarray) else Y
        out = [tension(k, l, d, Y[o] - a1, Y[o + 1] - a2, Y[o + 2] - a3, Y[v], Y[v + 1],
                       Y[v + 2])[0]
               for _, o, v, a1, a2, a3, k, l, d in self._body]
        if self._has_pp:
            k, l, d = self._pp
            out.append(tension(k, l, d, Y[15] - Y[12], Y[16] - Y[13], Y[17] - Y[14],
                               Y[6] - Y[3], Y[7] - Y[4], Y[8] - Y[5])[0])
        return out

    def tension_event(self, j: int):
        """Event function ``ev(t, y)``: the smooth tension of tether j (internal order).

        For :func:`scipy.integrate.solve_ivp`'s ``events`` (set ``terminal`` and
        ``direction`` on it).

        Examples
        --------
        >>> from gyricstab.analysis.equilibrium import equilibrium
        >>> from gyricstab.model.presets import plate_antenna
        >>> rhs = FastRHS(plate_antenna())
        >>> Y = rhs.eom.equilibrium_state(equilibrium(plate_antenna()))
        >>> bool(rhs.tension_event(0)(0.0, Y) == rhs.tensions(Y)[0])
        True
        """
        if j < len(self._body):
            _, o, v, a1, a2, a3, k, l, d = self._body[j]

            def ev(t, y):
                return tension(k, l, d, y[o] - a1, y[o + 1] - a2, y[o + 2] - a3,
                               y[v], y[v + 1], y[v + 2])[0]
        else:
            k, l, d = self._pp

            def ev(t, y):
                return tension(k, l, d, y[15] - y[12], y[16] - y[13], y[17] - y[14],
                               y[6] - y[3], y[7] - y[4], y[8] - y[5])[0]
        return ev

    def _taut(self, j: int, T: float, active) -> bool:
        if active is not None:
            return active[j]
        return T > 0.0 or not self.tension_only

    # -- f(t, Y) -------------------------------------------------------------------------
    def f(self, t: float, y: np.ndarray, active=None) -> np.ndarray:
        """The state derivative ``Y' = f(t, Y)`` (18,) of Eq. 39.

        Parameters
        ----------
        t : float
            Time [s] (t = 0 at periapsis on an eccentric orbit).
        y : ndarray (18,)
            State ``(w_R, p1', p2', theta, p1, p2)``.
        active : sequence of bool, optional
            Which tethers are taut (internal order); see the module notes.

        Examples
        --------
        >>> import numpy as np
        >>> from gyricstab.model.presets import plate_antenna
        >>> from gyricstab.analysis.equilibrium import equilibrium
        >>> rhs = FastRHS(plate_antenna())
        >>> Y = rhs.eom.equilibrium_state(equilibrium(plate_antenna()))
        >>> Y[3] = 0.1                                       # P1 moving at 0.1 m/s along 1
        >>> Yd = rhs.f(0.0, Y)
        >>> float(Yd[12])                                    # the rate of p1_x
        0.1
        >>> bool(np.allclose(Yd, rhs.eom(0.0, Y), rtol=0, atol=1e-12 * np.abs(Yd).max()))
        True
        """
        self.nfev += 1
        Y = y.tolist()
        (w1, w2, w3, a1, a2, a3, b1, b2, b3, t1, t2, t3,
         x1, x2, x3, z1, z2, z3) = Y
        nu_dot, G = self.orbit(t)
        m11, m12, m22 = self._mu11, self._mu12, self._mu22
        # c_i = sum_j mu_ij p_j, and their rates
        c11, c12, c13 = m11 * x1 + m12 * z1, m11 * x2 + m12 * z2, m11 * x3 + m12 * z3
        c21, c22, c23 = m12 * x1 + m22 * z1, m12 * x2 + m22 * z2, m12 * x3 + m22 * z3
        d11, d12, d13 = m11 * a1 + m12 * b1, m11 * a2 + m12 * b2, m11 * a3 + m12 * b3
        d21, d22, d23 = m12 * a1 + m22 * b1, m12 * a2 + m22 * b2, m12 * a3 + m22 * b3
        # system inertia, Eq. 30f: I_R + sum_i (p_i . c_i) 1 - p_i c_i^T
        pc = x1 * c11 + x2 * c12 + x3 * c13 + z1 * c21 + z2 * c22 + z3 * c23
        R = self._IR_list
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
        # tether forces (Eqs. 24-27): -T u on the end mass of a body tether (x from the
        # attachment to the mass); the P1-P2 tether (x from P1 to P2) pulls them together
        pointwise, two_sided = active is None, not self.tension_only
        for j, (m, o, v, q1, q2, q3, k, l, d) in enumerate(self._body):
            e1, e2, e3 = Y[o] - q1, Y[o + 1] - q2, Y[o + 2] - q3
            T, s = tension(k, l, d, e1, e2, e3, Y[v], Y[v + 1], Y[v + 2])
            if (T > 0.0 or two_sided) if pointwise else active[j]:
                g = T / s
                i0 = 3 * m
                out[i0] -= g * e1
                out[i0 + 1] -= g * e2
                out[i0 + 2] -= g * e3
        if self._has_pp:
            k, l, d = self._pp
            e1, e2, e3 = z1 - x1, z2 - x2, z3 - x3
            T, s = tension(k, l, d, e1, e2, e3, b1 - a1, b2 - a2, b3 - a3)
            if (T > 0.0 or two_sided) if pointwise else active[len(self._body)]:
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
        Ri = self._IRi_list
        wd1 = Ri[0][0] * q1 + Ri[0][1] * q2 + Ri[0][2] * q3
        wd2 = Ri[1][0] * q1 + Ri[1][1] * q2 + Ri[1][2] * q3
        wd3 = Ri[2][0] * q1 + Ri[2][1] * q2 + Ri[2][2] * q3
        n11, n12, n22 = self._mi11, self._mi12, self._mi22
        pa1 = n11 * r11 + n12 * r21 + (x2 * wd3 - x3 * wd2)
        pa2 = n11 * r12 + n12 * r22 + (x3 * wd1 - x1 * wd3)
        pa3 = n11 * r13 + n12 * r23 + (x1 * wd2 - x2 * wd1)
        pb1 = n12 * r11 + n22 * r21 + (z2 * wd3 - z3 * wd2)
        pb2 = n12 * r12 + n22 * r22 + (z3 * wd1 - z1 * wd3)
        pb3 = n12 * r13 + n22 * r23 + (z1 * wd2 - z2 * wd1)
        # Euler kinematics (Eq. 35 inverted, on floats): theta' = Pi^-1 (w_R + nu' o2)
        u1, u2 = w1 + nu_dot * o21, w2 + nu_dot * o22
        A = k3 * u1 - s3 * u2
        return np.array([
            wd1, wd2, wd3, pa1, pa2, pa3, pb1, pb2, pb3,
            A / k2, s3 * u1 + k3 * u2, w3 + nu_dot * o23 - s2 / k2 * A,
            a1, a2, a3, b1, b2, b3,
        ])

    __call__ = f

    # -- analytic Jacobian -----------------------------------------------------------------
    def jac(self, t: float, y: np.ndarray, active=None) -> np.ndarray:
        """The Jacobian ``d f / d Y`` (18 x 18) at (t, Y), derived by hand.

        ``active`` as for :meth:`f`: the Jacobian of ``f`` with that slack/taut pattern held.

        Examples
        --------
        >>> import numpy as np
        >>> from gyricstab.model.presets import plate_antenna
        >>> from gyricstab.analysis.equilibrium import equilibrium
        >>> rhs = FastRHS(plate_antenna())
        >>> Y = rhs.eom.equilibrium_state(equilibrium(plate_antenna()))
        >>> J = rhs.jac(0.0, Y)
        >>> bool(np.array_equal(J[12:18, 3:9], np.eye(6)))       # p' is the rate of p
        True
        """
        self.njev += 1
        y = np.asarray(y, dtype=float)
        nu_dot, G = self.orbit(t)
        w = y[0:3]
        pd = y[3:9].reshape(2, 3)
        th = y[9:12]
        p = y[12:18].reshape(2, 3)
        mu = self._mu
        c = mu @ p
        cd = mu @ pd
        inertia = self._IR + (p * c).sum() * _EYE3 - p.T @ c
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
        T_all = self.tensions(y.tolist())
        for j, (m, _o, _v, q1, q2, q3, k, _l, d) in enumerate(self._body):
            if not self._taut(j, T_all[j], active):
                continue
            dfx, dfv = _force_jacobian(p[m] - (q1, q2, q3), pd[m], k, d, T_all[j])
            r = slice(3 + 3 * m, 6 + 3 * m)
            Jr[r, 12 + 3 * m:15 + 3 * m] += dfx
            Jr[r, 3 + 3 * m:6 + 3 * m] += dfv
        if self._has_pp and self._taut(len(self._body), T_all[-1], active):
            k, _l, d = self._pp
            dfx, dfv = _force_jacobian(p[1] - p[0], pd[1] - pd[0], k, d, T_all[-1])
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
        wdot = self._IRi @ (rhs[0:3] - np.cross(p[0], rk[0]) - np.cross(p[1], rk[1]))
        for k in range(2):
            dwd = self._IRi @ skew(rk[k])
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
        wd = self._IRi @ torque
        Z = np.einsum("ij,jkm->ikm", self._mu_inv, X[3:9].reshape(2, 3, -1))
        out = np.empty_like(X)
        out[0:3] = wd
        out[3:6] = Z[0] + skew(p[0]) @ wd
        out[6:9] = Z[1] + skew(p[1]) @ wd
        return out
