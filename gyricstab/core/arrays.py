"""The numbers of a tethered system as plain arrays, batched, and its centroidal inertia.

One job: :class:`SystemArrays` holds what the kernels of :mod:`gyricstab.core` need of a
:class:`~gyricstab.model.system.TetheredSystem` (masses, inertia, tethers, orbit rate), with
optional leading batch dimensions (one entry per sweep point); :func:`system_inertia` is the
system's centroidal inertia (Eq. 30f) at given end-mass positions.

Examples
--------
>>> import numpy as np
>>> from gyricstab.model.presets import plate_antenna
>>> one = SystemArrays.from_system(plate_antenna())
>>> batch = SystemArrays.stack([one, SystemArrays.from_system(plate_antenna(rate=2.0))])
>>> batch.rate, batch.k.shape, batch.n_tethers
(array([1., 2.]), (2, 8), 8)
>>> p = np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]])
>>> system_inertia(batch, p).shape
(2, 3, 3)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["SystemArrays", "inertia_ratios", "system_inertia"]


@dataclass(frozen=True)
class SystemArrays:
    """The numbers of a :class:`~gyricstab.model.system.TetheredSystem`, as arrays.

    Every field may carry leading batch dimensions (one entry per sweep point); the tether
    *structure* (how many body tethers, which end mass each holds, whether a P1–P2 tether
    exists) is shared by the batch.  ``order`` maps the internal tether order (body tethers,
    then the P1–P2 tether) to the system's tether list.

    Examples
    --------
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> a.masses, a.tether_mass, float(a.rate)
    (array([200., 200.]), array([0, 0, 0, 0, 1, 1, 1, 1]), 1.0)
    >>> a.reduced_masses          # mu_ij = m_i (delta_ij - m_j / m_T) [kg]
    array([[171.42857143, -28.57142857],
           [-28.57142857, 171.42857143]])
    """

    body_mass: np.ndarray  # (...)
    body_inertia: np.ndarray  # (..., 3, 3)
    masses: np.ndarray  # (..., 2)
    tether_mass: np.ndarray  # (nb,) int: 0 for P1, 1 for P2
    attach: np.ndarray  # (..., nb, 3)
    length: np.ndarray  # (..., nb)
    k: np.ndarray  # (..., nb)
    d: np.ndarray  # (..., nb)
    has_pp: bool
    pp_length: np.ndarray  # (...)
    pp_k: np.ndarray  # (...)
    pp_d: np.ndarray  # (...)
    rate: np.ndarray  # (...) w_c [rad/s]
    eccentricity: np.ndarray  # (...)
    order: tuple[int, ...]
    names: tuple[str, ...]

    @classmethod
    def from_system(cls, system) -> SystemArrays:
        """Arrays of one system (no batch dimension).

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> SystemArrays.from_system(plate_antenna()).names[:2]
        ('body-P1#0', 'body-P1#1')
        """
        body = [t for t in system.tethers if t.is_body_tether]
        pp = system.mass_tether
        order = [system.tethers.index(t) for t in body] + (
            [system.tethers.index(pp)] if pp is not None else []
        )
        return cls(
            body_mass=np.asarray(system.body.mass, dtype=float),
            body_inertia=system.body.inertia_matrix,
            masses=np.array([system.p1.mass, system.p2.mass]),
            tether_mass=np.array([t.mass_index for t in body], dtype=int),
            attach=np.array([t.attach for t in body], dtype=float).reshape(len(body), 3),
            length=np.array([t.length for t in body], dtype=float),
            k=np.array([t.k for t in body], dtype=float),
            d=np.array([t.damping for t in body], dtype=float),
            has_pp=pp is not None,
            pp_length=np.asarray(pp.length if pp else 1.0, dtype=float),
            pp_k=np.asarray(pp.k if pp else 0.0, dtype=float),
            pp_d=np.asarray(pp.damping if pp else 0.0, dtype=float),
            rate=np.asarray(system.orbit.mean_motion, dtype=float),
            eccentricity=np.asarray(system.orbit.eccentricity, dtype=float),
            order=tuple(order),
            names=tuple(system.tethers[i].name for i in order),
        )

    @classmethod
    def stack(cls, items: list[SystemArrays]) -> SystemArrays:
        """Stack single-system arrays of one tether structure into a batch.

        Raises
        ------
        ParameterError
            The items differ in tether structure (end masses held, P1–P2 tether).

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> items = [SystemArrays.from_system(plate_antenna(stiffness=k)) for k in (1e4, 2e4)]
        >>> SystemArrays.stack(items).k[:, 0]
        array([10000., 20000.])
        """
        first = items[0]
        for it in items[1:]:
            if (
                it.has_pp != first.has_pp
                or it.tether_mass.shape != first.tether_mass.shape
                or np.any(it.tether_mass != first.tether_mass)
            ):
                raise ParameterError(
                    "tethers",
                    f"end masses {it.tether_mass.tolist()}, P1-P2 tether {bool(it.has_pp)}",
                    "the same tether structure at every sweep point (end masses "
                    f"{first.tether_mass.tolist()}, P1-P2 tether {bool(first.has_pp)})",
                )

        def st(name: str) -> np.ndarray:
            return np.stack([getattr(it, name) for it in items])

        return cls(
            body_mass=st("body_mass"), body_inertia=st("body_inertia"), masses=st("masses"),
            tether_mass=first.tether_mass, attach=st("attach"), length=st("length"),
            k=st("k"), d=st("d"), has_pp=first.has_pp, pp_length=st("pp_length"),
            pp_k=st("pp_k"), pp_d=st("pp_d"), rate=st("rate"),
            eccentricity=st("eccentricity"), order=first.order, names=first.names,
        )

    # The per-point fields, and how many trailing (per-system) dimensions each has.
    _BATCHED = (("body_mass", 0), ("body_inertia", 2), ("masses", 1), ("attach", 2),
                ("length", 1), ("k", 1), ("d", 1), ("pp_length", 0), ("pp_k", 0), ("pp_d", 0),
                ("rate", 0), ("eccentricity", 0))

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """The leading batch dimensions (``()`` for one system).

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> SystemArrays.from_system(plate_antenna()).batch_shape
        ()
        """
        return np.shape(self.rate)

    def take(self, idx) -> SystemArrays:
        """The batch members ``idx`` (an index array or mask over the batch dimension).

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> a = SystemArrays.stack([SystemArrays.from_system(plate_antenna(rate=r))
        ...                         for r in (1.0, 2.0, 3.0)])
        >>> a.take([2, 0]).rate
        array([3., 1.])
        """
        fields = {name: np.asarray(getattr(self, name))[idx] for name, _ in self._BATCHED}
        return SystemArrays(tether_mass=self.tether_mass, has_pp=self.has_pp,
                            order=self.order, names=self.names, **fields)

    def flatten(self) -> SystemArrays:
        """The same systems as a flat batch of ``prod(batch_shape)`` (one system: a batch of 1).

        Fields that do not vary may be stored unbroadcast (e.g. one body inertia for a whole
        batch of orbit rates); they are broadcast to the batch here.

        Examples
        --------
        >>> from gyricstab.model.presets import plate_antenna
        >>> SystemArrays.from_system(plate_antenna()).flatten().k.shape
        (1, 8)
        """
        shape = self.batch_shape
        n = int(np.prod(shape)) if shape else 1
        fields = {}
        for name, tail in self._BATCHED:
            v = np.asarray(getattr(self, name))
            item = v.shape[v.ndim - tail:]  # the per-system shape
            fields[name] = np.broadcast_to(v, (*shape, *item)).reshape(n, *item)
        return SystemArrays(tether_mass=self.tether_mass, has_pp=self.has_pp,
                            order=self.order, names=self.names, **fields)

    def in_system_order(self, values: np.ndarray) -> np.ndarray:
        """Per-tether values (..., n_tethers) from the internal order to the system's order.

        Examples
        --------
        >>> import numpy as np
        >>> from gyricstab.model.presets import plate_antenna
        >>> a = SystemArrays.from_system(plate_antenna())
        >>> a.in_system_order(np.arange(8.0))       # the preset lists body tethers first
        array([0., 1., 2., 3., 4., 5., 6., 7.])
        """
        values = np.asarray(values)
        out = np.empty_like(values)
        out[..., list(self.order)] = values
        return out

    # (cached: the Newton iterations and line searches ask for these at every evaluation)
    @functools.cached_property
    def total_mass(self) -> np.ndarray:
        """m_T [kg]."""
        return self.body_mass + self.masses.sum(-1)

    @functools.cached_property
    def reduced_masses(self) -> np.ndarray:
        """mu_ij = m_i (delta_ij - m_j / m_T), shape (..., 2, 2)."""
        m = self.masses
        eye = np.eye(2)
        return m[..., :, None] * (eye - m[..., None, :] / self.total_mass[..., None, None])

    @functools.cached_property
    def one_hot(self) -> np.ndarray:
        """(2, nb): 1 where body tether t holds end mass m (per-mass sums by matmul)."""
        return (np.arange(2)[:, None] == self.tether_mass[None, :]).astype(float)

    @property
    def n_tethers(self) -> int:
        """Number of tethers (body tethers plus the P1–P2 tether)."""
        return self.tether_mass.shape[0] + int(self.has_pp)


def system_inertia(arrays: SystemArrays, p: np.ndarray) -> np.ndarray:
    """Centroidal inertia of the system, Eq. 30f, for end-mass positions ``p`` (..., 2, 3).

    ``I = I_R + sum_ij mu_ij (p_i . p_j 1 - p_i p_j^T)`` [kg m^2], batched.

    Examples
    --------
    >>> import numpy as np
    >>> from gyricstab.model.presets import plate_antenna
    >>> a = SystemArrays.from_system(plate_antenna())
    >>> I = system_inertia(a, np.array([[0.0, 0.0, 300.0], [0.0, 0.0, -300.0]]))
    >>> bool(np.isclose(I[0, 0] - a.body_inertia[0, 0], 200.0 * 300.0**2 * 2))
    True
    """
    mu = arrays.reduced_masses
    c = np.einsum("...ij,...jk->...ik", mu, p)  # c_i = sum_j mu_ij p_j
    pc = np.einsum("...ik,...ik->...", p, c)  # sum_ij mu_ij p_i . p_j
    outer = np.einsum("...ik,...il->...kl", p, c)  # sum_ij mu_ij p_i p_j^T
    return arrays.body_inertia + pc[..., None, None] * np.eye(3) - outer


def inertia_ratios(inertia) -> tuple[np.ndarray, np.ndarray]:
    """The rigid-body gravity-gradient inertia ratios ``k1 = (I2 - I3)/I1``,
    ``k3 = (I2 - I1)/I3`` of system inertias (..., 3, 3) diagonal in F_R.

    These place a design in the classical (k1, k3) plane of a rigid body on a circular orbit
    (Lagrange region ``k1 > k3 > 0``; DeBra-Delp region for ``k3 < 0``), with axis 1
    along-track, 2 orbit normal, 3 nadir.

    Examples
    --------
    >>> k1, k3 = inertia_ratios(np.diag([2.0, 3.0, 1.0]))
    >>> float(k1), float(k3)
    (1.0, 1.0)
    """
    d = np.diagonal(np.asarray(inertia, dtype=float), axis1=-2, axis2=-1)
    I1, I2, I3 = d[..., 0], d[..., 1], d[..., 2]
    return (I2 - I3) / I1, (I2 - I1) / I3
