"""Eigenvalue sensitivities of Eq. 54: ``d lambda / dp``, the equilibrium's own dependence
included.

One job: the first derivatives of the eigenvalues (and damping ratios) of a tethered system's
linear model with respect to one of its parameters.  A parameter moves Eq. 54 twice: directly
(a stiffness, a mass, the orbit rate appear in the matrices) and through the equilibrium
``p0(p)`` the matrices are evaluated at, which Eq. 53 fixes.  Both are differentiated:

1. **the parameter's tangent** ``dA/dp`` of the system's arrays
   (:class:`~gyricstab.core.arrays.SystemArrays`: masses, inertia, tether lengths,
   stiffnesses, dampings, orbit rate): central differences of
   :meth:`~gyricstab.core.arrays.SystemArrays.from_system` over the parameter's ``build``
   (exact to rounding where the parameter enters the arrays linearly, as nearly all do;
   ``O(h^2)`` with ``h = 1e-6`` relative otherwise, e.g. ``orbit.altitude``);
2. **the equilibrium's derivative**, by implicit differentiation of the nine equations of
   the relative equilibrium (Eq. 53 at any attitude), ``r(theta0, p0, A) = 0``:
   ``J d(theta0, p0)/dp = -(d r / d A) dA/dp`` with the analytic Jacobian ``J`` of
   :func:`~gyricstab.core.eq53.relative_equilibrium_jacobian`; ``(d r / d A) dA/dp`` by a
   complex step through :func:`~gyricstab.core.eq53.relative_equilibrium_residual`;
3. **the matrices' derivatives** ``dM0/dp``, ``dG/dp``, ... by one complex step through
   :func:`~gyricstab.core.eq54.eq54_matrices` of the system turned to F_R'
   (:func:`~gyricstab.core.eq54.rotated_arrays`, the identity at ``theta0 = 0``) at
   ``(A + i h dA/dp, theta0 + i h dtheta0/dp, p0 + i h dp0/dp)`` (the
   core kernels pass complex arguments through; the complex step applies to the matrices,
   whose entries are real analytic in the parameter, not to the eigenvalues);
4. **each eigenvalue's derivative** from its right and left eigenvectors ``x``, ``y`` of the
   quadratic pencil ``Q(lambda) = lambda^2 M + lambda (G + D) + K``:

   ``d lambda / dp = - y^H (lambda^2 M' + lambda (G' + D') + K') x / y^H (2 lambda M + G + D) x``,

   and ``zeta = -Re lambda / |lambda|`` gives
   ``d zeta / dp = -Re(d lambda) / |lambda| + Re(lambda) Re(conj(lambda) d lambda) / |lambda|^3``.

About a tilted equilibrium (a design without the symmetry, whose principal axes are turned
by ``theta0`` from F_O) the attitude moves with the parameter, and both steps 2 and 3 follow
it; at a nadir-pointing one ``dtheta0/dp`` is zero.  For a multiple eigenvalue the
derivative is not defined (``separation`` tells how close the nearest other eigenvalue is).

Examples
--------
>>> import gyricstab as gs
>>> from gyricstab.analysis.parameters import parameter
>>> plate = gs.plate_antenna(length=120.0, width=80.0)
>>> (s,) = sensitivities(plate, parameter(plate, "orbit.rate"), modes=1)
>>> s.mode, round(s.frequency, 6)
('roll', 1.974192)
>>> round(s.relative.imag, 4)   # ~ the frequency: the rigid-body ones scale with w_c
1.9743
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..core.arrays import SystemArrays
from ..core.eq53 import relative_equilibrium_jacobian, relative_equilibrium_residual
from ..core.eq54 import eq54_matrices, rotate_positions, rotated_arrays
from ..core.tethers import tether_damping, tether_stiffness
from ..errors import ParameterError
from ..theory.modes import damping_ratio
from ..theory.stability import assess
from .linearize import LinearizedSystem, linearize

__all__ = ["MATRIX_NAMES", "Sensitivity", "matrix_derivatives", "sensitivities"]

#: The Eq. 54 matrices differentiated, by their names in :class:`LinearizedSystem`.
MATRIX_NAMES = ("mass", "gyric", "damping", "elastic", "centrifugal", "gravity")

_STEP = 1e-6  # relative step of the parameter's tangent
_CSTEP = 1e-30  # complex step
# the per-system numeric fields of SystemArrays (its structure fields excluded)
_FIELDS = tuple(f.name for f in dataclasses.fields(SystemArrays)
                if f.name not in ("tether_mass", "has_pp", "order", "names"))


def _tangent(build, value: float) -> tuple[SystemArrays, dict[str, np.ndarray]]:
    """The arrays at ``value`` and their derivative with respect to it (central differences)."""
    h = _STEP * (abs(value) if value else 1.0)
    a0 = SystemArrays.from_system(build(value))
    side = {}
    for sign in (1.0, -1.0):  # one-sided at the edge of the parameter's valid range
        try:
            side[sign] = SystemArrays.from_system(build(value + sign * h))
        except ParameterError:
            side[sign] = a0
    if side[1.0] is a0 and side[-1.0] is a0:
        raise ParameterError(f"{getattr(build, '__name__', 'parameter')}", value,
                             "a value with a valid neighbourhood (to differentiate)")
    ap, am = side[1.0], side[-1.0]
    width = h * ((ap is not a0) + (am is not a0))
    dA = {}
    for name in _FIELDS:
        dA[name] = (np.asarray(getattr(ap, name), dtype=float)
                    - np.asarray(getattr(am, name), dtype=float)) / width
    return a0, dA


def _perturbed(arrays: SystemArrays, dA: dict, h: float) -> SystemArrays:
    """``arrays + i h dA`` (a new instance: its cached reduced masses follow)."""
    return dataclasses.replace(arrays, **{
        name: np.asarray(getattr(arrays, name), dtype=float) + 1j * h * d
        for name, d in dA.items()})


def matrix_derivatives(system, param, lin: LinearizedSystem | None = None) -> dict:
    """The derivatives of the Eq. 54 matrices and of the equilibrium with respect to ``param``.

    Parameters
    ----------
    system : TetheredSystem
        The design (``param.build(param.value)`` should be it).
    param : Parameter
        See :func:`gyricstab.analysis.parameters.parameter`.
    lin : LinearizedSystem, optional
        The design's linear model, if at hand.

    Returns
    -------
    dict
        ``mass``, ``gyric``, ``damping``, ``elastic``, ``centrifugal``, ``gravity``: (9, 9)
        derivatives per unit of the parameter, of the matrices in the coordinates relative to
        the equilibrium (those of :func:`~gyricstab.linearize`); ``positions``: ``dp0/dp``
        (2, 3) [m per unit, F_R]; ``attitude``: ``d theta0/dp`` (3,) [rad per unit] (zero for
        a design that stays nadir-pointing); ``linearized``: the LinearizedSystem.

    Examples
    --------
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> from gyricstab.analysis.parameters import parameter
    >>> plate = gs.plate_antenna(length=120.0, width=80.0)
    >>> d = matrix_derivatives(plate, parameter(plate, "orbit.rate"))
    >>> d["positions"].round(3).tolist()   # the masses ride out as w_c grows [m / (rad/s)]
    [[0.0, 0.0, 4.704], [0.0, 0.0, -4.704]]
    >>> bool(np.abs(d["mass"]).max() > 1e6)   # so M0, which has no w_c, changes through them
    True
    """
    if lin is None:
        lin = linearize(system)
    arrays, dA = _tangent(param.build, float(param.value))
    p0 = lin.equilibrium.positions
    th0 = np.asarray(getattr(lin.equilibrium, "attitude", np.zeros(3)), dtype=float)
    h = _CSTEP
    ac = _perturbed(arrays, dA, h)
    # the nine equations of the relative equilibrium (attitude and end masses): a parameter
    # that changes the products of inertia tilts the equilibrium, and that moves Eq. 54 too
    ra, rf, _ = relative_equilibrium_residual(ac, th0.astype(complex), p0.astype(complex))
    dr = np.concatenate([ra, rf.ravel()]).imag / h  # d r / d A . dA
    J = relative_equilibrium_jacobian(arrays, th0, p0)
    dx = -np.linalg.lstsq(J, dr, rcond=None)[0]  # least squares: a pinned (degenerate) yaw
    dth, dp0 = dx[:3], dx[3:].reshape(2, 3)
    thc, pc = th0 + 1j * h * dth, p0 + 1j * h * dp0
    # Eq. 54 in the coordinates relative to the equilibrium: of the system turned to F_R'
    # (eq54_relative, on the complex attitude, which it would make real)
    ar, pr = rotated_arrays(ac, thc), rotate_positions(thc, pc)
    with warnings.catch_warnings():  # (the real tether blocks, replaced below)
        warnings.simplefilter("ignore", np.exceptions.ComplexWarning)
        mats = eq54_matrices(ar, pr)
    # the tether blocks (the lower-right 6 x 6 of K and D) straight from their kernels:
    # eq54_matrices stores them in real arrays, which would drop the complex step
    mats["elastic"] = np.zeros((9, 9), dtype=complex)
    mats["elastic"][3:, 3:] = tether_stiffness(ar, pr)
    mats["damping"] = np.zeros((9, 9), dtype=complex)
    mats["damping"][3:, 3:] = tether_damping(ar, pr)
    out = {k: mats[k].imag / h for k in MATRIX_NAMES}
    out["positions"] = dp0
    out["attitude"] = dth
    out["linearized"] = lin
    return out


@dataclass(frozen=True)
class Sensitivity:
    """The first derivative of one mode's eigenvalue with respect to one parameter.

    Attributes
    ----------
    parameter : str
    mode : str
        The mode's label.
    eigenvalue : complex
        The (dense) eigenvalue, ``Im >= 0`` [rad/s].
    derivative : complex
        ``d lambda / dv`` per unit of the parameter's value ``v`` (for a relative parameter
        ``v`` is the factor, so this is ``p d lambda / dp``).
    relative : complex
        ``v d lambda / dv`` (the change of lambda for a 100 % change of the parameter).
    damping_ratio : float
    d_damping_ratio : float
        ``d zeta / dv``.
    frequency : float
        ``Im lambda`` [rad/s].
    separation : float
        Distance to the nearest other eigenvalue, relative to ``|lambda|`` (small: nearly
        multiple, the derivative ill-conditioned).

    Examples
    --------
    >>> s = Sensitivity("orbit.rate", "yaw", -1e-5 + 0.6j, -1e-5 + 0.6j, -1e-5 + 0.6j,
    ...                 1.6e-5, 0.0, 0.6, 0.1)
    >>> s.d_growth_rate, s.d_frequency
    (-1e-05, 0.6)
    """

    parameter: str
    mode: str
    eigenvalue: complex
    derivative: complex
    relative: complex
    damping_ratio: float
    d_damping_ratio: float
    frequency: float
    separation: float

    @property
    def d_growth_rate(self) -> float:
        """``d Re lambda / dv`` [rad/s per unit]."""
        return float(self.derivative.real)

    @property
    def d_frequency(self) -> float:
        """``d Im lambda / dv`` [rad/s per unit]."""
        return float(self.derivative.imag)

    def to_dict(self) -> dict:
        """JSON-safe dict (complex numbers as ``[re, im]``)."""
        from ..theory.modes import to_jsonable

        return to_jsonable({f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


def least_damped(report, n: int) -> list:
    """The ``n`` modes of a :class:`~gyricstab.StabilityReport` with the smallest damping
    ratio (growing modes first; real eigenvalues by their growth rate).

    Examples
    --------
    >>> import gyricstab as gs
    >>> rep = gs.assess(gs.linearize(gs.plate_antenna(length=120.0, width=80.0)))
    >>> [(m.label, float(m.damping_ratio).__round__(8)) for m in least_damped(rep, 2)]
    [('roll', 3.8e-06), ('yaw', 8.95e-06)]
    """
    def key(m):
        z = m.damping_ratio
        return (z if math.isfinite(z) else 0.0, -m.growth_rate)

    return sorted(report.modes, key=key)[:n]


def sensitivities(system, param, *, modes=3, lin: LinearizedSystem | None = None,
                  report=None) -> list[Sensitivity]:
    """``d lambda / dv`` and ``d zeta / dv`` of the least damped modes, for one parameter.

    Parameters
    ----------
    system : TetheredSystem
        The design.
    param : Parameter
        The parameter (:func:`gyricstab.analysis.parameters.parameter`); ``v`` is its value.
    modes : int or sequence of Mode
        How many of the least damped modes (:func:`least_damped`), or the modes themselves
        (from :func:`~gyricstab.assess` of the same system).
    lin, report : optional
        The design's LinearizedSystem and StabilityReport, if at hand.

    Returns
    -------
    list of Sensitivity

    Examples
    --------
    >>> import gyricstab as gs
    >>> from gyricstab.analysis.parameters import parameter
    >>> plate = gs.plate_antenna(length=120.0, width=80.0)
    >>> s = sensitivities(plate, parameter(plate, "tethers.length", relative=True), modes=2)
    >>> [(x.mode, bool(x.d_frequency > 0)) for x in s]    # longer tethers, faster modes
    [('roll', True), ('yaw', True)]
    """
    d = matrix_derivatives(system, param, lin)
    lin = d["linearized"]
    if report is None:
        report = assess(lin)
    chosen = least_damped(report, modes) if isinstance(modes, int) else list(modes)
    n = lin.mass.shape[0]
    M = lin.mass
    C = lin.gyric + lin.damping
    dM = d["mass"]
    dC = d["gyric"] + d["damping"]
    dK = d["elastic"] + d["centrifugal"] + d["gravity"]
    w, vl, vr = sla.eig(lin.state_matrix(), left=True, right=True)
    v = float(param.value)
    out = []
    for m in chosen:
        target = complex(m.growth_rate_dense, m.frequency)
        j = int(np.argmin(np.abs(w - target)))
        lam = complex(w[j])
        x = vr[:n, j]
        y = np.linalg.solve(M, vl[n:, j])
        num = np.conj(y) @ ((lam * lam) * dM + lam * dC + dK) @ x
        den = np.conj(y) @ (2.0 * lam * M + C) @ x
        dlam = complex(-num / den)
        a = abs(lam)
        dz = (-dlam.real / a + lam.real * (np.conj(lam) * dlam).real / a**3) if a else 0.0
        others = np.delete(w, j)
        sep = float(np.min(np.abs(others - lam)) / a) if a and len(others) else float("inf")
        out.append(Sensitivity(param.name, m.label, lam, dlam, v * dlam,
                               damping_ratio(lam), float(dz), float(lam.imag), sep))
    return out
