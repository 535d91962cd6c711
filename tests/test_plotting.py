"""Every chart renders (Agg) on a real sweep, with the right labels."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest

import gyricstab as gs
from gyricstab.analysis import plotting
from gyricstab.analysis.sweep import sweep


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("charts")
    base = gs.plate_antenna(length=120.0, width=80.0)
    grid = sweep(base, {"orbit.rate": np.geomspace(0.3, 10, 5),
                        "tethers.stiffness": np.geomspace(1e2, 1e5, 4)},
                 path=d / "g.csv", modes_path=d / "gm.csv", progress=False)
    sweep(base, {"tethers.damping": np.geomspace(1.0, 1e4, 8)}, path=d / "l.csv",
          modes_path=d / "lm.csv", progress=False)
    return grid, pd.read_csv(d / "gm.csv"), pd.read_csv(d / "lm.csv")


def test_stability_map(runs):
    df = runs[0]
    ax = plotting.stability_map(df, "orbit.rate", "tethers.stiffness")
    assert ax.get_xlabel() == "orbit rate $w_c$ [rad/s]"
    assert ax.get_ylabel() == "tether stiffness $k$ [N/m] (every tether)"
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "asymptotically stable" in texts and "unstable" in texts
    assert "no equilibrium / error" in texts  # this grid has slack-tether points


def test_loci(runs):
    ax = plotting.loci(runs[2], "tethers.damping", quantity="damping_ratio")
    assert ax.get_xlabel() == "tether damping $d$ [N s/m] (every tether)"
    assert ax.get_ylabel() == "damping ratio $\\zeta$"
    assert len(ax.lines) == runs[2]["branch"].nunique()
    labels = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"yaw", "pitch", "roll"} <= labels


def test_k1k3_plane(runs):
    ax = plotting.k1k3_plane(runs[0])
    assert ax.get_xlabel().startswith("$k_1") and ax.get_ylabel().startswith("$k_3")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:2] == ["Lagrange region", "DeBra–Delp region"]
    # the 120 x 80 plate is in the Lagrange region (k1 > k3 > 0) at every solved point of
    # the sweep, and not in the DeBra-Delp region
    ok = runs[0][runs[0]["status"] == "ok"]
    assert len(ok)
    inside, debra_delp = plotting._lagrange_debra_delp(ok["k1"].to_numpy(), ok["k3"].to_numpy())
    assert inside.all() and not debra_delp.any()


def test_eigenvalue_plane(runs):
    ax = plotting.eigenvalue_plane(runs[1], "orbit.rate")
    assert ax.get_ylabel() == "Im $\\lambda$ / $w_c$"
    assert ax.get_xscale() == "symlog"
    assert ax.figure.axes[-1].get_ylabel() == "orbit rate $w_c$ [rad/s]"  # the colour bar


def test_save_chart(runs, tmp_path):
    from gyricstab.model.spec import Axis

    axes = [Axis("orbit.rate", [1.0]), Axis("tethers.stiffness", [1.0])]
    for kind in ("map", "k1k3", "eigenvalues"):
        p = plotting.save_chart(runs[0], axes, kind, tmp_path / f"{kind}.png", modes=runs[1])
        assert p.stat().st_size > 1000
