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


@pytest.fixture(autouse=True)
def _close_figures():
    """The drawing functions make pyplot figures when given no Axes: close them."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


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
    assert ax.get_ylabel() == "tether stiffness $k$ [N/m] (body tethers)"
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "unstable" in texts
    # this grid has slack-tether points: named for what they are, not "error"
    assert "no equilibrium" in texts and not any(t.startswith("error") for t in texts)


def test_loci(runs):
    ax = plotting.loci(runs[2], "tethers.damping", quantity="damping_ratio")
    assert ax.get_xlabel() == "tether damping $d$ [N s/m] (body tethers)"
    assert ax.get_ylabel() == "damping ratio $\\zeta$"
    nb = runs[2]["branch"].nunique()
    assert len(ax.lines) == nb
    # one legend entry per branch, no two alike, and no two lines of the same colour and style
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(labels) == nb and len(set(labels)) == nb
    assert {"yaw", "pitch", "roll"} <= set(labels)
    looks = {(ln.get_color(), ln.get_linestyle()) for ln in ax.lines}
    assert len(looks) == nb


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


def _grid(verdict, xs=(0.8, 0.9, 1.0, 1.1, 1.2), ys=(1.0, 2.0, 3.0, 4.0), **cols):
    g = pd.DataFrame([(a, b) for a in xs for b in ys], columns=["a", "b"])
    g["verdict"] = [verdict(a, b) for a, b in zip(g["a"], g["b"], strict=True)]
    for k, f in cols.items():
        g[k] = [f(a, b) for a, b in zip(g["a"], g["b"], strict=True)]
    return g


def _fill(ax):
    """The categories (indices into VERDICT_COLORS) of the map's fine fill, as an array."""
    mesh = ax.collections[0]
    return np.asarray(mesh.get_array()).reshape(mesh._coordinates.shape[0] - 1, -1)


def test_a_drift_on_one_line_is_drawn_as_a_line_not_a_band():
    """A square plate's drift exists only at aspect ratio 1: the map draws a line at
    x = 1.0 and continues the regions either side up to it (it was a band 0.1 wide)."""
    g = _grid(lambda a, b: "unstable" if a < 1.0 else "drift" if a == 1.0
              else "asymptotically_stable",
              max_real_per_wc=lambda a, b: 0.1 if a < 1.0 else 0.0 if a == 1.0 else -0.1)
    ax = plotting.stability_map(g, "a", "b", slow_orbits=None)
    names = list(plotting.VERDICT_COLORS)
    fill = _fill(ax)
    assert names.index("drift") not in set(fill.ravel())  # no drift area at all
    mesh = ax.collections[0]
    xe = np.unique(mesh._coordinates[..., 0])
    xc = 0.5 * (xe[1:] + xe[:-1])
    row = fill[0]
    # the unstable / stable edge is at the drift line, x = 1.0, to one fine cell
    edge = xc[np.flatnonzero(row == names.index("asymptotically_stable"))[0]]
    assert abs(edge - 1.0) < 0.1 / 8
    lines = [ln for ln in ax.lines if ln.get_color() == plotting.VERDICT_COLORS["drift"]]
    assert len(lines) == 1 and set(lines[0].get_xdata()) == {1.0}
    assert sorted(lines[0].get_ydata()) == [0.5, 4.5]  # over the whole column
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "drift (Jordan block)\non a line only" in texts


def test_map_boundaries_run_between_the_points_not_along_cells():
    """A diagonal stable/unstable edge: the fill's boundary follows the diagonal (it lies
    within 0.35 grid spacings of the line half-way between the points), where cells would
    make a staircase up to half a spacing off."""
    xs = ys = np.arange(12.0)
    g = _grid(lambda a, b: "unstable" if b > a + 0.5 else "asymptotically_stable", xs, ys,
              max_real_per_wc=lambda a, b: 0.1 if b > a + 0.5 else -0.1)
    ax = plotting.stability_map(g, "a", "b", contours=False, slow_orbits=None)
    fill = _fill(ax)
    coords = ax.collections[0]._coordinates
    xc = 0.5 * (coords[0, 1:, 0] + coords[0, :-1, 0])
    yc = 0.5 * (coords[1:, 0, 1] + coords[:-1, 0, 1])
    unstable = fill == list(plotting.VERDICT_COLORS).index("unstable")
    # along each column away from the ends, the first unstable fine cell
    off = []
    for i in range(len(xc)):
        if 2.0 < xc[i] < 9.0:
            off.append(yc[np.argmax(unstable[:, i])] - (xc[i] + 0.5))
    assert np.max(np.abs(off)) < 0.35


def test_map_names_no_equilibrium_and_shades_slow_damping_with_or_without_columns():
    """no equilibrium is a category of its own (its status, or the message of an older CSV);
    an asymptotically stable point damped slower than N orbits is shaded apart, from the
    efold_orbits column where there is one, else from max_real_per_wc."""
    old = pd.DataFrame({"verdict": ["asymptotically_stable", "asymptotically_stable",
                                    "error", "error"],
                        "max_real_per_wc": [-1e-4, -0.01, np.nan, np.nan],
                        "status": ["ok", "ok", "error", "error"],
                        "message": ["", "", "SlackTetherError: tether(s) body-P1#0 ...",
                                    "LinAlgError: singular"]})
    # 1 / (2 pi 1e-4) = 1592 orbits > 100; 1 / (2 pi 0.01) = 15.9 orbits < 100
    assert plotting.map_categories(old).tolist() == [
        "slow", "asymptotically_stable", "no_equilibrium", "error"]
    assert plotting.map_categories(old, slow_orbits=None)[0] == "asymptotically_stable"
    assert plotting.map_categories(old, slow_orbits=2000.0)[0] == "asymptotically_stable"
    new = old.assign(status=["ok", "ok", "no_equilibrium", "error"],
                     efold_orbits=[50.0, 500.0, np.nan, np.nan], message="")
    assert plotting.map_categories(new).tolist() == [
        "asymptotically_stable", "slow", "no_equilibrium", "error"]
    g = _grid(lambda a, b: "asymptotically_stable" if a < 1.0 else "error",
              max_real_per_wc=lambda a, b: -1e-5 if a < 0.9 else -0.1 if a < 1.0 else np.nan,
              status=lambda a, b: "ok" if a < 1.0 else "no_equilibrium")
    ax = plotting.stability_map(g, "a", "b", slow_orbits=100.0)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:3] == ["asymptotically stable",
                         "asymptotically stable,\ndamped slower than 100 orbits",
                         "no equilibrium"]


def test_map_axes_in_km_and_plain_log_ticks():
    g = _grid(lambda a, b: "asymptotically_stable", xs=(300e3, 800e3, 2000e3),
              ys=(20.0, 60.0, 180.0, 540.0), max_real_per_wc=lambda a, b: -0.1)
    g = g.rename(columns={"a": "orbit.altitude", "b": "preset.tether_length"})
    ax = plotting.stability_map(g, "orbit.altitude", "preset.tether_length")
    assert ax.get_xlabel() == "orbit altitude [km]"
    assert ax.xaxis.get_major_formatter()(1.0e6, 0) == "1000"  # data in m, ticks in km
    assert ax.get_yscale() == "log"
    assert ax.yaxis.get_major_formatter()(200.0, 0) == "200"  # not 2 x 10^2


def test_map_contour_labels_sit_beside_their_lines(runs):
    ax = plotting.stability_map(runs[0], "orbit.rate", "tethers.stiffness")
    labels = [t for t in ax.texts if t.get_text().startswith(("-1e", "1e"))]
    assert labels
    for t in labels:  # offset from the point on the line by 9 pt
        assert np.hypot(*t.xyann) == pytest.approx(9.0)


def test_map_draws_boundaries_given():
    """boundaries= draws each traced curve (DataFrames of gs.boundary with along) on the
    map's axes, named in the legend."""
    g = _grid(lambda a, b: "unstable" if a < 1.0 else "asymptotically_stable",
              max_real_per_wc=lambda a, b: 0.1 if a < 1.0 else -0.1)
    curve = pd.DataFrame({"b": [1.0, 2.0, 3.0], "a": [0.95, 1.0, 1.05], "branch": 0,
                          "status": "refined", "lo": np.nan, "hi": np.nan})
    curve.attrs.update(path="a", along="b")
    ax = plotting.stability_map(g, "a", "b", boundaries=[curve])
    drawn = [ln for ln in ax.lines if list(ln.get_xdata()) == [0.95, 1.0, 1.05]]
    assert len(drawn) == 1 and list(drawn[0].get_ydata()) == [1.0, 2.0, 3.0]
    assert "boundary (traced)" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_k1k3_separates_coincident_verdicts_and_has_its_own_title():
    df = pd.DataFrame({"k1": [0.5, 0.5, 0.2], "k3": [0.2, 0.2, 0.1], "status": "ok",
                       "verdict": ["asymptotically_stable", "unstable", "unstable"],
                       "max_real_per_wc": [-0.1, 0.1, 0.1]})
    ax = plotting.k1k3_plane(df)
    pts = [c for c in ax.collections if c.get_offsets().shape[0] and c.get_zorder() == 3]
    assert len(pts) == 2
    # the same (k1, k3) lands 5 pt apart on the figure, vertically
    a, b = (c.get_offset_transform().transform(c.get_offsets()[0]) for c in pts)
    dpi = ax.figure.dpi
    assert a[0] == pytest.approx(b[0]) and abs(a[1] - b[1]) == pytest.approx(5.0 * dpi / 72)
    # drawn from the same sweep as its map, it says what it is
    assert plotting.CHARTS["k1k3"].title.format(title="T") == (
        "the points in the rigid body's (k1, k3) plane\nT")
    assert plotting.CHARTS["map"].title.format(title="T") == "T"


def test_mode_labels_are_distinct_on_an_asymmetric_design(tmp_path):
    """The labels of a spectrum's oscillating modes name each coordinate once: on this
    design the largest participation alone called two modes "P1 cross-track" and none
    "P2 cross-track" (the modes table, and so the loci legend, showed the same)."""
    from systems import asymmetric_system

    from gyricstab.theory.modes import mode_labels

    system = asymmetric_system()
    labels = [m.label for m in gs.assess(gs.linearize(system)).modes]
    assert len(labels) == 9 and len(set(labels)) == 9
    assert {"P1 cross-track", "P2 cross-track"} <= set(labels)
    sweep(system, {"body.mass": [1.0 * system.body.mass]}, path=tmp_path / "p.csv",
          modes_path=tmp_path / "m.csv", progress=False)
    table = pd.read_csv(tmp_path / "m.csv")
    assert sorted(table["label"]) == sorted(labels)
    # the rule: the assignment with the largest total participation, not each mode's largest
    P = np.array([[0.5, 0.4, 0.1], [0.6, 0.1, 0.3], [0.2, 0.3, 0.5]])
    assert mode_labels(P, ("p1_y", "p2_y", "theta2")) == [
        "P2 cross-track", "P1 cross-track", "pitch"]


def test_map_marks_precision_limited_points_and_names_folded_ones():
    """precision_limited points keep their verdict's colour and get a marker; folded points
    (no periodic motion) are a category of their own; an undamped verdict alone at one
    point is a point, not a line."""
    g = _grid(lambda a, b: "asymptotically_stable", max_real_per_wc=lambda a, b: -0.1,
              status=lambda a, b: "precision_limited" if (a, b) == (0.9, 2.0)
              else "folded" if a == 1.2 else "ok")
    g.loc[(g["a"] == 1.0) & (g["b"] == 3.0), "verdict"] = "stable"
    ax = plotting.stability_map(g, "a", "b")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == ["asymptotically stable", "stable (an undamped mode)\nat single points",
                     "folded (no periodic motion)", "precision limited\n(the message says why)"]
    marks = [c for c in ax.collections[1:] if c.get_offsets().shape[0]]
    assert len(marks) == 1 and marks[0].get_offsets().tolist() == [[0.9, 2.0]]
    stable = [ln for ln in ax.lines if ln.get_color() == plotting.VERDICT_COLORS["stable"]]
    assert len(stable) == 1 and stable[0].get_marker() == "D"
    assert list(stable[0].get_xdata()) == [1.0] and list(stable[0].get_ydata()) == [3.0]


def test_the_command_line_passes_the_slow_damping_orbits(runs, tmp_path, monkeypatch):
    """`gyricstab plot --slow-orbits N` reaches the chart (0: no shade); the default is
    SLOW_ORBITS, shown in --help."""
    seen = []
    monkeypatch.setattr(plotting, "save_chart",
                        lambda *a, **k: seen.append(k["slow_orbits"]) or tmp_path / "x.png")
    csv = tmp_path / "g.csv"
    runs[0].to_csv(csv, index=False)
    base = ["plot", str(csv), "--x", "orbit.rate", "--y", "tethers.stiffness", "-o",
            str(tmp_path / "m.png")]
    for extra in ([], ["--slow-orbits", "0"], ["--slow-orbits", "2500"]):
        assert cli.main(base + extra) == 0
    assert seen == [plotting.SLOW_ORBITS, None, 2500.0]
    help_text = cli.build_parser()._subparsers._group_actions[0].choices["plot"].format_help()
    assert "default: 100)" in " ".join(help_text.split())


def test_map_draws_no_contours_of_rounding_on_undamped_points():
    """A 'stable' (undamped) or 'drift' point's largest real part is zero by its verdict: the
    column's rounding (+-1e-15, as on the Floquet (k_p, e) map) must not be contoured, while
    the unstable points' real growth rates still are."""
    rng = np.random.default_rng(3)
    g = _grid(lambda a, b: "unstable" if a >= 1.1 else "stable",
              max_real_per_wc=lambda a, b: 10 ** (a - 2.0) if a >= 1.1
              else rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-16, -14))
    ax = plotting.stability_map(g, "a", "b", slow_orbits=None)
    labels = [t.get_text() for t in ax.texts]
    assert not any("e-1" in t for t in labels), labels  # no 1e-15 / -1e-16 contours
    only_stable = _grid(lambda a, b: "stable",
                        max_real_per_wc=lambda a, b: rng.choice([-1.0, 1.0]) * 1e-15)
    ax = plotting.stability_map(only_stable, "a", "b", slow_orbits=None)
    assert not ax.texts
