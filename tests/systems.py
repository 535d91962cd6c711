"""Systems shared by the tests (built here, not read from files, so each test states them)."""

from __future__ import annotations

import dataclasses

import numpy as np

import gyricstab as gs
from gyricstab.core.arrays import SystemArrays, system_inertia
from gyricstab.core.eq53 import solve_positions


def asymmetric_system(rate: float = 1.0, damping_scale: float = 1.0) -> gs.TetheredSystem:
    """Nothing symmetric: unequal masses, scattered attachments, unequal stiffnesses and
    damping, a P1-P2 tether; the body's inertia is chosen so that the *system* inertia is
    diagonal at equilibrium (as Eq. 53 requires)."""
    body_tethers = [
        ("P1", (40.0, 30.0, 2.0), 1.1e4, 90.0),
        ("P1", (-35.0, 25.0, -1.0), 2.3e4, 150.0),
        ("P1", (5.0, -45.0, 3.0), 1.7e4, 60.0),
        ("P2", (30.0, -20.0, -2.0), 2.9e4, 210.0),
        ("P2", (-25.0, -30.0, 1.0), 1.3e4, 40.0),
        ("P2", (-10.0, 40.0, 0.5), 2.0e4, 120.0),
        ("P2", (45.0, 35.0, -1.5), 0.8e4, 75.0),
    ]
    p1 = np.array([7.0, -4.0, 250.0])
    p2 = np.array([-5.0, 6.0, -220.0])
    tethers = []
    for mass, attach, k, d in body_tethers:
        span = np.linalg.norm((p1 if mass == "P1" else p2) - attach)
        tethers.append(gs.Tether("body", mass, length=0.995 * span, stiffness=k,
                                 damping=d * damping_scale, attach=attach))
    tethers.append(gs.Tether("P1", "P2", length=0.998 * np.linalg.norm(p2 - p1),
                             stiffness=6.0e3, damping=30.0 * damping_scale))
    provisional = gs.TetheredSystem(
        orbit=gs.Orbit(rate=rate),
        body=gs.RigidBody(800.0, (4.0e6, 5.0e6, 7.0e6)),
        p1=gs.PointMass(150.0, tuple(p1)),
        p2=gs.PointMass(260.0, tuple(p2)),
        tethers=tuple(tethers),
        name="asymmetric test system",
    )
    arrays = SystemArrays.from_system(provisional)
    p, _, _, ok = solve_positions(arrays, np.array([p1, p2]))
    assert ok
    from_masses = system_inertia(arrays, p) - arrays.body_inertia
    body_inertia = np.diag([4.0e6, 5.0e6, 7.0e6]) - (from_masses - np.diag(np.diag(from_masses)))
    return dataclasses.replace(provisional, body=gs.RigidBody(800.0, body_inertia))


def dumbbell(rate: float = 1.0, stiffness: float = 1e4) -> gs.TetheredSystem:
    """Two masses on one P1-P2 tether; a small untethered body rides at the centroid."""
    return gs.TetheredSystem(
        orbit=gs.Orbit(rate=rate),
        body=gs.RigidBody(1.0, (1.0, 1.0, 1.0)),
        p1=gs.PointMass(100.0, (0.0, 0.0, 100.0)),
        p2=gs.PointMass(100.0, (0.0, 0.0, -100.0)),
        tethers=(gs.Tether("P1", "P2", length=199.0, stiffness=stiffness),),
    )


def random_design(seed: int, *, rate: float | None = 1.0, altitude: float | None = None,
                  tilt_deg: float = 10.0, pp: bool | None = None, stiffness_scale: float = 3.0,
                  offset: float = 6.0) -> gs.TetheredSystem:
    """A random asymmetric design, reproducible from ``seed`` (issue 11's "new user" designs).

    A box body turned by a random rotation of up to ``tilt_deg`` (so its inertia has products
    of inertia in F_R), 3-4 tethers on P1 and 3-5 on P2 attached at random body points,
    unequal end masses (100-320 kg), stiffnesses (``stiffness_scale`` x 5e3..3e4 N/m) and
    dampings, a P1-P2 tether at random (or as ``pp`` says); the lengths are designed
    (:func:`gyricstab.design_lengths`) so that the tethers are taut at the nadir force
    balance with the masses at random points ``offset`` m off the nadir axis.  Redrawn
    until that design exists.  The tilted equilibrium of a design need not be taut.
    """
    from scipy.spatial.transform import Rotation

    from gyricstab.errors import GyricstabError

    rng = np.random.default_rng(seed)
    for _ in range(200):
        a, b, c = rng.uniform(60, 140), rng.uniform(60, 140), rng.uniform(2, 12)
        m_body = rng.uniform(600, 1500)
        moments = m_body / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
        R = Rotation.from_rotvec(np.radians(tilt_deg) * rng.uniform(-1, 1, 3) / np.sqrt(3))
        R = R.as_matrix()
        inertia = R @ np.diag(moments) @ R.T
        m1, m2 = rng.uniform(100, 320, 2)
        p1 = np.array([*rng.uniform(-offset, offset, 2), rng.uniform(200, 320)])
        p2 = np.array([*rng.uniform(-offset, offset, 2), -rng.uniform(180, 300)])
        tethers = []
        for mass, n_t in (("P1", rng.integers(3, 5)), ("P2", rng.integers(3, 6))):
            for _ in range(n_t):
                att = (rng.uniform(-a / 2, a / 2), rng.uniform(-b / 2, b / 2),
                       rng.uniform(-c / 2, c / 2))
                tethers.append(gs.Tether("body", mass, length=100.0,
                                         stiffness=stiffness_scale * rng.uniform(5e3, 3e4),
                                         damping=rng.uniform(10, 250), attach=att))
        if (bool(rng.integers(0, 2)) if pp is None else pp):
            tethers.append(gs.Tether("P1", "P2", length=100.0,
                                     stiffness=stiffness_scale * rng.uniform(2e3, 1e4),
                                     damping=rng.uniform(5, 60)))
        orbit = gs.Orbit(altitude=altitude) if altitude is not None else gs.Orbit(rate=rate)
        system = gs.TetheredSystem(
            orbit=orbit, body=gs.RigidBody(m_body, inertia),
            p1=gs.PointMass(m1, tuple(p1)), p2=gs.PointMass(m2, tuple(p2)),
            tethers=tuple(tethers), name=f"random-{seed}",
        )
        try:
            return gs.design_lengths(system, p1, p2)
        except GyricstabError:
            continue
    raise RuntimeError(f"no taut design for seed {seed}")  # pragma: no cover


def v_bridle(EA: float = 3e8, altitude: float = 500e3, length: float = 300.0,
             plate=(100.0, 100.0)) -> gs.TetheredSystem:
    """A plate whose end masses each hang from two tethers at (+-L/2, 0, 0): a V bridle.

    Along the orbit normal (y) the masses are held only by the tethers' geometric stiffness
    T/s and the tidal field: the modes that feel the tension itself.
    """
    from gyricstab.model.presets import plate_inertia

    L, W = plate
    h = float(np.sqrt(length**2 - (L / 2) ** 2))
    tethers = [gs.Tether("body", who, length=length, EA=EA, damping=5.0,
                         attach=(sx * L / 2, 0.0, 0.0))
               for who in ("P1", "P2") for sx in (1.0, -1.0)]
    return gs.TetheredSystem(
        orbit=gs.Orbit(altitude=altitude), body=gs.RigidBody(1000.0, plate_inertia(1000.0, L, W)),
        p1=gs.PointMass(200.0, (0.0, 0.0, h)), p2=gs.PointMass(200.0, (0.0, 0.0, -h)),
        tethers=tuple(tethers), name="V bridle")
