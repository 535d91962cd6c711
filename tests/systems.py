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
