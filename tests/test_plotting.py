"""Every chart renders (Agg) on a real sweep, with the right labels."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest

import gyricstab as gs
from gyricstab import cli
from gyricstab.analysis import plotting
from gyricstab.analysis.sweep import sweep
from gyricstab.errors import ConfigError
from gyricstab.model.spec import CHART_KINDS, Axis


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
    axes = [Axis("orbit.rate", [1.0]), Axis("tethers.stiffness", [1.0])]
    for kind in ("map", "k1k3", "eigenvalues"):
        p = plotting.save_chart(runs[0], axes, kind, tmp_path / f"{kind}.png", modes=runs[1])
        assert p.stat().st_size > 1000
    p = plotting.save_chart(None, [Axis("tethers.damping", [1.0])], "loci",
                            tmp_path / "loci.png", modes=runs[2])
    assert p.stat().st_size > 1000
    assert sorted(f.name for f in tmp_path.iterdir()) == [
        "eigenvalues.png", "k1k3.png", "loci.png", "map.png"]  # no temporary file left


def test_the_registry_names_the_spec_chart_kinds(capsys):
    """The sweep files' chart kinds (the model validates them and cannot import plotting)
    are the registry's, in order; so are the command line's --kind choices."""
    assert tuple(plotting.CHARTS) == CHART_KINDS
    assert all(k == v.name for k, v in plotting.CHARTS.items())
    assert {k for k in CHART_KINDS if plotting.needs_modes(k)} == {"loci", "eigenvalues"}
    parser = cli.build_parser()
    for k in CHART_KINDS:
        assert parser.parse_args(["plot", "o.csv", "--x", "a", "-o", "o.png",
                                  "--kind", k]).kind == k
    with pytest.raises(SystemExit):
        parser.parse_args(["plot", "--help"])
    assert "--kind {" + ",".join(CHART_KINDS) + "}" in capsys.readouterr().out


def test_save_chart_refuses_what_a_kind_cannot_draw(runs, tmp_path):
    one = [Axis("orbit.rate", [1.0])]
    with pytest.raises(ConfigError, match=r"chart_kind = 'map' needs two axes \(or --y\); "
                                          r"the sweep has 1: \['orbit.rate'\]"):
        plotting.save_chart(runs[0], one, "map", tmp_path / "m.png")
    with pytest.raises(ConfigError, match="chart_kind = 'loci' draws the modes table"):
        plotting.save_chart(runs[0], one, "loci", tmp_path / "l.png")
    with pytest.raises(ConfigError, match=r"chart_kind = 'pie': expected one of \['map'"):
        plotting.save_chart(runs[0], one, "pie", tmp_path / "p.png")
    assert list(tmp_path.iterdir()) == []
