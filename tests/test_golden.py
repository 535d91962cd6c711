"""The shipped systems against stored golden values (tests/data/golden.json).

Regenerate with ``python tests/data/make_golden.py`` only for a change meant to alter them.
Eigenvalues are compared to 1e-9 of the spectral radius (the dense eigensolver's resolution is
~1e-13 of it here), positions to 1e-9 m, tensions to 1e-9 relative.
"""

import json
import pathlib

import numpy as np
import pytest

import gyricstab as gs

ROOT = pathlib.Path(__file__).parents[1]
DATA = json.loads((pathlib.Path(__file__).parent / "data" / "golden.json").read_text())


@pytest.mark.parametrize("stem", sorted(DATA["systems"]))
def test_golden(stem):
    ref = DATA["systems"][stem]
    lin = gs.linearize(gs.load_system(ROOT / "sweeps" / "systems" / f"{stem}.toml"))
    lam = lin.eigenvalues()
    lam_ref = np.array([complex(*z) for z in ref["eigenvalues"]])
    radius = np.max(np.abs(lam_ref))
    # match each stored eigenvalue to its nearest (sorting is fragile at 1e-16 ties)
    dist = np.abs(lam[:, None] - lam_ref[None, :])
    assert np.max(dist.min(axis=0)) < 1e-9 * radius
    assert np.max(dist.min(axis=1)) < 1e-9 * radius
    assert np.allclose(lin.equilibrium.p1, ref["p1"], rtol=0, atol=1e-9)
    assert np.allclose(lin.equilibrium.p2, ref["p2"], rtol=0, atol=1e-9)
    assert np.allclose(lin.equilibrium.tensions, ref["tensions"], rtol=1e-9, atol=0)
