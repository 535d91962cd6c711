"""An independent model of the tethered antenna, for cross-checking the package.

Written from first principles without reading ``gyricstab.core.dynamics``, ``.linearize`` or
``.equilibrium``; only the input classes (:mod:`gyricstab.model.system`) are used.  The formulation
differs from the package's on purpose:

* Newtonian, not Lagrangian: every point is tracked in the Hill (Clohessy-Wiltshire) frame O
  of a circular reference orbit -- axes o1 along-track, o2 negative orbit normal, o3 nadir --
  so the state has 24 numbers, the system centroid's own CW motion included.
* The body's attitude is a rotation vector phi (C = exp([phi x]) maps body components to O
  components) with the *inertial* angular velocity omega in body axes, integrated through
  Euler's equations.

Derivation (sketch)
-------------------
Reference point on the circular orbit at R = -R_c o3 from the planet; its velocity is along
+o1, so the orbit normal R x V is along -o2, and O turns at W = -w o2 (w^2 = mu / R_c^3).
Gravity at R + r to first order in r / R_c, minus the reference point's own (which balances
the frame's acceleration): a_g = -w^2 (r - 3 o3 (o3 . r)); for r = z o3 this is +2 w^2 z o3,
away from the reference point, i.e. outward along the local vertical as it must be.  The
relative acceleration in the rotating frame is then

    r'' = a_g - 2 W x r' - W x (W x r) + F / m.

The tidal field on the body gives its centre the force m_R a_g(r_b) and, since the body's
first moment about its centre vanishes, the torque

    int rho x (3 w^2 o3 (o3 . rho)) dm = 3 w^2 n x (I_R n),   n = C^T o3,

about its centre.  Body kinematics: dC/dt (seen in O) = C [omega_rel x] with omega_rel =
omega - C^T W, and for C = exp([phi x]) that gives phi' = J_r(phi)^{-1} omega_rel.

A tether from body point a to mass P_i has the ends A = r_b + C a (velocity r_b' + C
(omega_rel x a)) and r_i; e = r_i - A, s = |e|, T = k (s - l) + d s' (floored at zero when
tension-only); P_i feels -T e/s, the body +T e/s at A, i.e. the torque a x C^T (T e/s).
The P1-P2 tether pulls P1 by +T e/s and P2 by -T e/s with e = r2 - r1.

Everything is written with plain arithmetic (no abs, no conjugation, branches on real parts)
so complex-step derivatives of :meth:`IndependentModel.rhs` are exact.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import fsolve

__all__ = ["IndependentModel"]

O1 = np.array([1.0, 0.0, 0.0])
O2 = np.array([0.0, 1.0, 0.0])
O3 = np.array([0.0, 0.0, 1.0])

# state layout
RB, VB, PHI, OMEGA, R1, V1, R2, V2 = (slice(3 * i, 3 * i + 3) for i in range(8))


def cross(a, b):
    """a x b for real or complex 3-vectors (no conjugation)."""
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def hat(v):
    """The matrix [v x]."""
    return np.array([[0.0 * v[0], -v[2], v[1]],
                     [v[2], 0.0 * v[0], -v[0]],
                     [-v[1], v[0], 0.0 * v[0]]])


def _coefficients(th2):
    """sin t / t, (1 - cos t) / t^2, and (1/t^2 - (1 + cos t) / (2 t sin t)) as functions of
    t^2 (all even in t), by series near zero."""
    if abs(th2.real) < 1e-6:
        a = 1.0 - th2 / 6.0 + th2**2 / 120.0 - th2**3 / 5040.0
        b = 0.5 - th2 / 24.0 + th2**2 / 720.0 - th2**3 / 40320.0
        c = 1.0 / 12.0 + th2 / 720.0 + th2**2 / 30240.0 + th2**3 / 1209600.0
        return a, b, c
    t = np.sqrt(th2)
    a = np.sin(t) / t
    b = (1.0 - np.cos(t)) / th2
    c = 1.0 / th2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t))
    return a, b, c


def rotation(phi):
    """C = exp([phi x]) (body components -> frame components)."""
    a, b, _ = _coefficients(dot(phi, phi))
    K = hat(phi)
    return np.eye(3) + a * K + b * (K @ K)


def inverse_right_jacobian(phi):
    """J_r(phi)^{-1}, with C^T dC/dt = [J_r phi' x]."""
    _, _, c = _coefficients(dot(phi, phi))
    K = hat(phi)
    return np.eye(3) + 0.5 * K + c * (K @ K)


def euler123(C):
    """1-2-3 Euler angles (theta1, theta2, theta3) with C = R1(theta1) R2(theta2) R3(theta3),
    R_k the active rotation about axis k: the body is reached from the orbit frame by
    turning about o1, then the new axis 2, then the new axis 3."""
    th2 = np.arcsin(C[0, 2])
    th1 = np.arctan2(-C[1, 2], C[2, 2])
    th3 = np.arctan2(-C[0, 1], C[0, 0])
    return np.array([th1, th2, th3])


def log_rotation(C):
    """The rotation vector of a rotation matrix (angle < pi)."""
    cos_t = np.clip(0.5 * (np.trace(C) - 1.0), -1.0, 1.0)
    t = np.arccos(cos_t)
    v = 0.5 * np.array([C[2, 1] - C[1, 2], C[0, 2] - C[2, 0], C[1, 0] - C[0, 1]])
    return v if t < 1e-8 else v * (t / np.sin(t))


class IndependentModel:
    """Newtonian 24-state model of body + two end masses + tethers in the Hill frame."""

    def __init__(self, system):
        self.w = system.orbit.mean_motion
        self.m_body = system.body.mass
        self.inertia = np.array(system.body.inertia_matrix, dtype=float)
        self.inertia_inv = np.linalg.inv(self.inertia)
        self.m = (system.p1.mass, system.p2.mass)
        self.m_total = self.m_body + self.m[0] + self.m[1]
        self.guess = (np.array(system.p1.position), np.array(system.p2.position))
        # (kind, i, attach, l, k, d): kind "body" with mass index i, or "pair"
        self.tethers = []
        for t in system.tethers:
            if t.is_body_tether:
                self.tethers.append(("body", t.mass_index, np.array(t.attach), t.length,
                                     t.k, t.damping))
            else:
                self.tethers.append(("pair", -1, None, t.length, t.k, t.damping))
        self.W = -self.w * O2  # frame rate in frame components

    # -- dynamics ---------------------------------------------------------------------
    def field(self, r, v):
        """Acceleration of a free particle at r, r' in the rotating Hill frame."""
        w, W = self.w, self.W
        tidal = -w * w * (r - 3.0 * O3 * dot(O3, r))
        return tidal - 2.0 * cross(W, v) - cross(W, cross(W, r))

    def tether_state(self, x, tension_only=True):
        """Per tether: (tension, unit vector from its first to its second end, attach)."""
        C = rotation(x[PHI])
        w_rel = x[OMEGA] - C.T @ self.W
        pos = (x[R1], x[R2])
        vel = (x[V1], x[V2])
        out = []
        for kind, i, a, l, k, d in self.tethers:
            if kind == "body":
                e = pos[i] - (x[RB] + C @ a)
                de = vel[i] - (x[VB] + C @ cross(w_rel, a))
            else:
                e = pos[1] - pos[0]
                de = vel[1] - vel[0]
            s = dot(e, e) ** 0.5  # (not np.sqrt: also works on mpmath numbers)
            T = k * (s - l) + d * dot(e, de) / s
            if tension_only and T.real < 0.0:
                T = 0.0 * T
            out.append((T, e / s, a))
        return out

    def rhs(self, t, x, tension_only=True):
        x = np.asarray(x)
        C = rotation(x[PHI])
        omega = x[OMEGA]
        w_rel = omega - C.T @ self.W
        f_body = 0.0 * x[RB]
        torque = 0.0 * x[RB]
        f_mass = [0.0 * x[RB], 0.0 * x[RB]]
        for (kind, i, a, *_), (T, u, _) in zip(self.tethers, self.tether_state(x, tension_only),
                                               strict=True):
            if kind == "body":
                f_body = f_body + T * u
                f_mass[i] = f_mass[i] - T * u
                torque = torque + cross(a, C.T @ (T * u))
            else:
                f_mass[0] = f_mass[0] + T * u
                f_mass[1] = f_mass[1] - T * u
        n = C.T @ O3
        I = self.inertia
        torque = torque + 3.0 * self.w**2 * cross(n, I @ n)
        domega = self.inertia_inv @ (torque - cross(omega, I @ omega))
        dphi = inverse_right_jacobian(x[PHI]) @ w_rel
        return np.concatenate([
            x[VB], self.field(x[RB], x[VB]) + f_body / self.m_body,
            dphi, domega,
            x[V1], self.field(x[R1], x[V1]) + f_mass[0] / self.m[0],
            x[V2], self.field(x[R2], x[V2]) + f_mass[1] / self.m[1],
        ])

    # -- equilibrium ------------------------------------------------------------------
    def nominal_state(self, p1, p2, phi=(0.0, 0.0, 0.0)):
        """Centroid at rest at the origin, body attitude exp([phi x]), end masses at p1, p2
        (body axes, from the body's centre), everything at rest in the rotating frame."""
        C = rotation(np.asarray(phi, dtype=float))
        p1, p2 = C @ np.asarray(p1), C @ np.asarray(p2)
        rb = -(self.m[0] * p1 + self.m[1] * p2) / self.m_total
        x = np.zeros(24, dtype=np.result_type(p1, p2, float))
        x[RB], x[R1], x[R2] = rb, rb + p1, rb + p2
        x[PHI] = phi
        x[OMEGA] = C.T @ self.W
        return x

    def equilibrium(self, xtol=1e-13):
        """Solve the end masses' force balance for p1, p2 from the system's guesses.

        The guesses often put the tethers exactly at their unstrained length, where a
        tension-only law has a kink; the search therefore uses two-sided springs (and an
        exact complex-step Jacobian), and the solution is then checked to be taut.
        Returns (p1, p2, tensions, rhs at the equilibrium state)."""
        def forces(p, tension_only=False):
            x = self.nominal_state(p[:3], p[3:])
            f = self.rhs(0.0, x, tension_only=tension_only)
            return np.concatenate([self.m[0] * f[V1], self.m[1] * f[V2]])

        def jac(p):
            J = np.empty((6, 6))
            for j in range(6):
                dp = np.zeros(6, dtype=complex)
                dp[j] = 1e-30j
                J[:, j] = forces(p + dp).imag / 1e-30
            return J

        p = np.concatenate(self.guess)
        p = fsolve(forces, p, fprime=jac, xtol=xtol)
        for _ in range(2):  # Newton polish to the last bits
            p = p - np.linalg.solve(jac(p), forces(p))
        x = self.nominal_state(p[:3], p[3:])
        tensions = np.array([T.real for T, _, _ in self.tether_state(x, tension_only=False)])
        if np.any(tensions <= 0.0):
            raise ValueError(f"equilibrium with slack tethers: {tensions}")
        return p[:3], p[3:], tensions, self.rhs(0.0, x)

    # -- linearization ----------------------------------------------------------------
    def jacobian(self, x0, h=1e-30):
        """d rhs / d x at x0 by complex step (24 x 24)."""
        n = x0.size
        J = np.empty((n, n))
        for j in range(n):
            dx = np.zeros(n, dtype=complex)
            dx[j] = h * 1j
            J[:, j] = self.rhs(0.0, x0 + dx).imag / h
        return J

    def centroid_split(self):
        """The matrix P with y = P x, y = (centroid r, r', phi, omega, r1 - rb, r1' - rb',
        r2 - rb, r2' - rb'): the centroid's CW motion and the internal motion."""
        P = np.zeros((24, 24))
        eye = np.eye(3)
        mT = self.m_total
        P[RB, RB] = self.m_body / mT * eye
        P[RB, R1] = self.m[0] / mT * eye
        P[RB, R2] = self.m[1] / mT * eye
        P[VB, VB] = self.m_body / mT * eye
        P[VB, V1] = self.m[0] / mT * eye
        P[VB, V2] = self.m[1] / mT * eye
        P[PHI, PHI] = eye
        P[OMEGA, OMEGA] = eye
        for r, v in ((R1, V1), (R2, V2)):
            P[r, r] = eye
            P[r, RB] = -eye
            P[v, v] = eye
            P[v, VB] = -eye
        return P


# -- the package's generalized coordinates (for comparing simulations) ------------------
def _axis_rotation(k, angle):
    c, s = np.cos(angle), np.sin(angle)
    i, j = (k + 1) % 3, (k + 2) % 3
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def dcm123(theta):
    """C = R1(theta1) R2(theta2) R3(theta3) (active rotations; body -> orbit components)."""
    return _axis_rotation(0, theta[0]) @ _axis_rotation(1, theta[1]) @ _axis_rotation(2, theta[2])


def euler_rate_matrix(theta):
    """E with omega_rel (body axes) = E theta' for the 1-2-3 sequence."""
    R2, R3 = _axis_rotation(1, theta[1]), _axis_rotation(2, theta[2])
    return np.column_stack([R3.T @ R2.T @ O1, R3.T @ O2, O3])


def state_from_coordinates(model, q, qdot):
    """The 24-state of generalized coordinates q = (theta1..3, p1 (3), p2 (3)) -- 1-2-3 Euler
    angles of the body relative to the orbit frame and the end masses' positions from the
    body's centre in body axes -- and their rates, with the system centroid at rest at the
    reference point."""
    q, qdot = np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)
    C = dcm123(q[:3])
    w_rel = euler_rate_matrix(q[:3]) @ qdot[:3]
    rel = [C @ q[3:6], C @ q[6:9]]
    drel = [C @ (qdot[3:6] + cross(w_rel, q[3:6])), C @ (qdot[6:9] + cross(w_rel, q[6:9]))]
    m1, m2, mT = model.m[0], model.m[1], model.m_total
    rb = -(m1 * rel[0] + m2 * rel[1]) / mT
    vb = -(m1 * drel[0] + m2 * drel[1]) / mT
    x = np.zeros(24)
    x[RB], x[VB] = rb, vb
    x[PHI] = log_rotation(C)
    x[OMEGA] = w_rel + C.T @ model.W
    x[R1], x[V1] = rb + rel[0], vb + drel[0]
    x[R2], x[V2] = rb + rel[1], vb + drel[1]
    return x


def coordinates_from_state(model, x):
    """Inverse of :func:`state_from_coordinates` (q, qdot), plus the centroid (r, r')."""
    C = rotation(x[PHI])
    theta = euler123(C)
    w_rel = x[OMEGA] - C.T @ model.W
    q = [theta]
    qdot = [np.linalg.solve(euler_rate_matrix(theta), w_rel)]
    for r, v in ((R1, V1), (R2, V2)):
        p = C.T @ (x[r] - x[RB])
        q.append(p)
        qdot.append(C.T @ (x[v] - x[VB]) - cross(w_rel, p))
    m = (model.m_body, model.m[0], model.m[1])
    centroid = (m[0] * x[RB] + m[1] * x[R1] + m[2] * x[R2]) / model.m_total
    dcentroid = (m[0] * x[VB] + m[1] * x[V1] + m[2] * x[V2]) / model.m_total
    return np.concatenate(q), np.concatenate(qdot), np.concatenate([centroid, dcentroid])


# -- an extended-precision reference (optional: needs mpmath) ---------------------------
def extended_precision_eigenvalues(system, dps=45):
    """The 18 internal eigenvalues of this model, linearized and solved in ``dps``-digit
    arithmetic (mpmath): the system's double inputs taken as exact.  A reference that is
    free of double-precision conditioning (e.g. for damping ratios of 1e-12)."""
    import mpmath as mp

    with mp.workdps(dps):
        def big(a):
            return np.array([mp.mpf(float(v)) for v in np.ravel(a)],
                            dtype=object).reshape(np.shape(a))

        model = IndependentModel(system)
        p1, p2, _, _ = model.equilibrium()
        model.w = mp.mpf(model.w)
        model.W = -model.w * big(O2)
        model.inertia = big(model.inertia)
        inv = mp.inverse(mp.matrix(model.inertia.tolist()))
        model.inertia_inv = np.array([[inv[i, j] for j in range(3)] for i in range(3)],
                                     dtype=object)
        model.m_body = mp.mpf(model.m_body)
        model.m = tuple(mp.mpf(v) for v in model.m)
        model.m_total = model.m_body + model.m[0] + model.m[1]
        model.tethers = [(kind, i, None if a is None else big(a), mp.mpf(l), mp.mpf(k),
                          mp.mpf(d)) for kind, i, a, l, k, d in model.tethers]

        def derivative(f, x, n, h):
            J = mp.matrix(len(f(x)), n)
            for j in range(n):
                dx = np.array([mp.mpf(0)] * n, dtype=object)
                dx[j] = h
                col = (f(x + dx) - f(x - dx)) / (2 * h)
                for i in range(len(col)):
                    J[i, j] = col[i]
            return J

        def forces(p):
            f = model.rhs(0.0, model.nominal_state(p[:3], p[3:]), tension_only=False)
            return np.concatenate([model.m[0] * f[V1], model.m[1] * f[V2]])

        p = big(np.concatenate([p1, p2]))
        h = mp.mpf(10) ** (-(dps // 2 - 2))
        for _ in range(3):
            step = mp.lu_solve(derivative(forces, p, 6, h), mp.matrix(forces(p).tolist()))
            p = p - np.array([step[i] for i in range(6)], dtype=object)
        x0 = model.nominal_state(p[:3], p[3:])
        J = derivative(lambda x: model.rhs(0.0, x), x0, 24, h)
        P = mp.matrix(model.centroid_split().tolist())
        Jy = P * J * mp.inverse(P)
        A = mp.matrix(18, 18)
        for i in range(18):
            for j in range(18):
                A[i, j] = Jy[6 + i, 6 + j]
        return np.array([complex(v) for v in mp.eig(A, left=False, right=False)])
