"""Charts of sweeps (matplotlib): stability maps, loci, the (k1, k3) plane, eigenvalues.

One job: draw a sweep's tables.  Every drawing function takes ``ax=None`` (then it makes a
new figure) and returns the Axes; none of them calls ``show()``.  :data:`CHARTS` is the
registry of chart kinds (one :class:`ChartKind` each: its drawing function, the tables it
draws, the options it needs); :func:`save_chart` draws one kind into a PNG through it, for
the command line and the sweep files.

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import gyricstab as gs
>>> from gyricstab.analysis.sweep import sweep
>>> df = sweep(gs.plate_antenna(length=120.0, width=80.0),
...            {"orbit.rate": [0.5, 1.0, 2.0], "tethers.stiffness": [5e3, 2e4, 8e4]},
...            progress=False)
>>> ax = stability_map(df, "orbit.rate", "tethers.stiffness")
>>> ax.get_xlabel(), ax.get_ylabel()
('orbit rate $w_c$ [rad/s]', 'tether stiffness $k$ [N/m] (every tether)')
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..model.files import atomic_path
from .sweepio import read_sweep

__all__ = [
    "CHARTS",
    "VERDICT_COLORS",
    "ChartData",
    "ChartKind",
    "axis_label",
    "eigenvalue_plane",
    "k1k3_plane",
    "loci",
    "needs_modes",
    "save_chart",
    "stability_map",
]

#: Colour of each verdict in the charts.
VERDICT_COLORS = {
    "asymptotically_stable": "#4daf4a",
    "stable": "#a6d96a",
    "drift": "#fdae61",
    "unstable": "#d7191c",
    "error": "#bdbdbd",
}
_VERDICT_TEXT = {
    "asymptotically_stable": "asymptotically stable",
    "stable": "stable (undamped mode)",
    "drift": "drift (Jordan block)",
    "unstable": "unstable",
    "error": "no equilibrium / error",
}
_LABELS = {
    "orbit.rate": "orbit rate $w_c$ [rad/s]",
    "orbit.altitude": "orbit altitude [m]",
    "orbit.eccentricity": "eccentricity",
    "body.mass": "body mass [kg]",
    "masses.P1.mass": "end mass P1 [kg]",
    "masses.P2.mass": "end mass P2 [kg]",
    "stiffness": "tether stiffness $k$ [N/m]",
    "k": "tether stiffness $k$ [N/m]",
    "EA": "tether axial rigidity EA [N]",
    "length": "tether unstrained length [m]",
    "damping": "tether damping $d$ [N s/m]",
    "preset.length": "plate length (along-track) [m]",
    "preset.width": "plate width (cross-track) [m]",
    "preset.aspect_ratio": "plate aspect ratio length/width (same area)",
    "preset.tether_length": "corner tether length [m]",
    "preset.stand_off": "end-mass stand-off from the plate [m]",
    "preset.end_mass": "end mass (each) [kg]",
    "preset.mass": "plate mass [kg]",
    "preset.EA": "tether axial rigidity EA [N]",
    "preset.stiffness": "tether stiffness $k$ [N/m]",
    "preset.damping": "tether damping $d$ [N s/m]",
    "preset.attach_fraction": "attachment radius (fraction of the half-diagonal)",
    "preset.rate": "orbit rate $w_c$ [rad/s]",
    "preset.altitude": "orbit altitude [m]",
    "preset.pitch_ratio": "pitch inertia ratio $k_p = (I_1 - I_3) / I_2$",
}


def axis_label(column: str) -> str:
    """Axis label with units for a sweep column (a parameter path, or ``scale:<path>``).

    Examples
    --------
    >>> axis_label("tethers[3].length")
    'tether unstrained length [m] (tethers[3])'
    >>> axis_label("scale:tethers.stiffness")
    'tether stiffness $k$ (x base value) (every tether)'
    """
    scale = column.startswith("scale:")
    path = column.removeprefix("scale:")
    if path in _LABELS:
        text = _LABELS[path]
        where = ""
    else:
        head, _, attr = path.rpartition(".")
        text = _LABELS.get(attr, path)
        where = "" if text == path else (" (every tether)" if head == "tethers" else
                                         " (P1-P2 tether)" if head == "tether_P1P2" else
                                         f" ({head})")
    if scale:
        return text.split(" [")[0] + " (x base value)" + where
    return text + where


def _is_log(values) -> bool:
    v = np.unique(np.asarray(values, dtype=float))
    if len(v) < 3 or np.any(v <= 0) or v[-1] / v[0] < 20:
        return False
    d = np.diff(np.log(v))
    return bool(np.std(d) < 0.05 * np.mean(d))


def _edges(v: np.ndarray, log: bool) -> np.ndarray:
    t = np.log(v) if log else v
    if len(t) == 1:
        mid = np.array([t[0] - 0.5, t[0] + 0.5]) if not log else np.array([t[0] - 0.1,
                                                                          t[0] + 0.1])
    else:
        inner = 0.5 * (t[1:] + t[:-1])
        mid = np.concatenate([[t[0] - (inner[0] - t[0])], inner, [t[-1] + (t[-1] - inner[-1])]])
    return np.exp(mid) if log else mid


def _new_ax(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    return ax


def stability_map(df, x: str, y: str, ax=None, logx: bool | None = None,
                  logy: bool | None = None, contours: bool = True):
    """Regions coloured by verdict over two axes, with contours of ``max_real_per_wc``.

    Parameters
    ----------
    df : pandas.DataFrame
        A grid sweep (:func:`gyricstab.analysis.sweep.sweep`).
    x, y : str
        Axis columns.
    ax : matplotlib Axes, optional
    logx, logy : bool, optional
        Logarithmic axes (default: when the values are geometrically spaced).
    contours : bool
        Draw contours of the largest real part / w_c: solid where > 0 (growth), dashed
        where < 0 (decay).

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ax = _new_ax(ax)
    xs = np.unique(df[x].to_numpy(float))
    ys = np.unique(df[y].to_numpy(float))
    logx = _is_log(xs) if logx is None else logx
    logy = _is_log(ys) if logy is None else logy
    names = list(VERDICT_COLORS)
    code = np.full((len(ys), len(xs)), np.nan)
    zre = np.full((len(ys), len(xs)), np.nan)
    ix = np.searchsorted(xs, df[x].to_numpy(float))
    iy = np.searchsorted(ys, df[y].to_numpy(float))
    code[iy, ix] = [names.index(v) if v in names else names.index("error") for v in df["verdict"]]
    zre[iy, ix] = df["max_real_per_wc"].to_numpy(float)
    cmap = ListedColormap([VERDICT_COLORS[n] for n in names])
    ax.pcolormesh(_edges(xs, logx), _edges(ys, logy), code, cmap=cmap, vmin=-0.5,
                  vmax=len(names) - 0.5, shading="flat")
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    handles = [Patch(facecolor=VERDICT_COLORS[n], label=_VERDICT_TEXT[n])
               for n in names if n in set(df["verdict"])]
    if contours and len(xs) > 1 and len(ys) > 1 and np.isfinite(zre).sum() > 3:
        X, Y = np.meshgrid(xs, ys)
        finite = zre[np.isfinite(zre)]
        pos, neg = finite[finite > 0], -finite[finite < 0]
        drawn = False
        for vals, sign, style in ((pos, 1.0, "solid"), (neg, -1.0, "dashed")):
            if not len(vals):
                continue
            lo, hi = np.floor(np.log10(vals.min())), np.ceil(np.log10(vals.max()))
            dec = 10.0 ** np.arange(lo, hi + 1)
            if len(dec) > 4:
                dec = dec[:: int(np.ceil(len(dec) / 4))]
            levels = np.sort(sign * dec)
            field = np.ma.masked_where(~np.isfinite(zre) | (sign * zre <= 0), zre)
            cs = ax.contour(X, Y, field, levels=levels, colors="k",
                            linestyles=style, linewidths=0.8)
            if len(cs.allsegs) and any(len(s) for s in cs.allsegs):
                ax.clabel(cs, fmt=lambda v: f"{v:+.0e}", fontsize=7)
                drawn = True
        if drawn:
            handles += [Line2D([], [], color="k", lw=0.8, label="max Re $\\lambda$ / $w_c$ > 0"),
                        Line2D([], [], color="k", lw=0.8, ls="--",
                               label="max Re $\\lambda$ / $w_c$ < 0")]
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(y))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              title="verdict", title_fontsize=8, frameon=False)
    return ax


def _branch_labels(modes):
    return modes.groupby("branch")["label"].agg(lambda s: s.value_counts().index[0])


def loci(modes, x: str, ax=None, quantity: str = "frequency_per_wc", logx: bool | None = None,
         logy: bool | None = None, min_points: int = 2):
    """Mode loci over one axis: one line per tracked branch, coloured by mode label.

    Parameters
    ----------
    modes : pandas.DataFrame
        The modes table of a sweep (``modes_path=``), one row per point and mode.
    x : str
        The swept axis column.
    quantity : str
        ``frequency_per_wc``, ``frequency_rad_s``, ``damping_ratio`` or ``growth_rate_rad_s``.
    min_points : int
        Branches present at fewer points are drawn as markers only.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _new_ax(ax)
    labels = _branch_labels(modes)
    kinds = sorted(set(labels))
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    color = {k: cmap(i % 10) for i, k in enumerate(kinds)}
    yv = modes[quantity].to_numpy(float)
    logy = (quantity == "damping_ratio" and np.all(yv[np.isfinite(yv)] > 0)) \
        if logy is None else logy
    for b, grp in modes.groupby("branch"):
        g = grp.sort_values(x)
        style = "-" if len(g) >= min_points else "none"
        ax.plot(g[x], g[quantity], linestyle=style, marker=".", ms=3, lw=1.2,
                color=color[labels[b]])
    logx = _is_log(modes[x]) if logx is None else logx
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    from matplotlib.lines import Line2D

    ax.legend(handles=[Line2D([], [], color=color[k], lw=1.5, label=k) for k in kinds],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False,
              title="mode (dominant coordinate)", title_fontsize=8)
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel({"frequency_per_wc": "frequency / $w_c$",
                   "frequency_rad_s": "frequency [rad/s]",
                   "damping_ratio": "damping ratio $\\zeta$",
                   "growth_rate_rad_s": "growth rate Re $\\lambda$ [rad/s]"}.get(quantity,
                                                                                  quantity))
    return ax


def _lagrange_debra_delp(k1, k3):
    """Masks of the Lagrange and DeBra–Delp regions of the rigid gravity-gradient body."""
    pitch = k1 > k3
    a = 1.0 + 3.0 * k1 + k1 * k3
    rollyaw = (a > 0) & (k1 * k3 > 0) & (a * a > 16.0 * k1 * k3)
    return pitch & (k3 > 0), pitch & rollyaw & (k1 < 0)


def k1k3_plane(df, ax=None):
    """The (k1, k3) plane of the rigid gravity-gradient body, with the sweep's points.

    ``k1 = (I2 - I3)/I1``, ``k3 = (I2 - I1)/I3`` of the system inertia at each point; the
    Lagrange region (``k1 > k3 > 0``: I2 > I1 > I3) and the DeBra–Delp region (k1, k3 < 0
    with the roll–yaw conditions) are where a rigid body with the same inertia is stable.

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.patches import Patch

    ax = _new_ax(ax)
    g = np.linspace(-1.0, 1.0, 801)
    K1, K3 = np.meshgrid(g, g)
    lag, ddl = _lagrange_debra_delp(K1, K3)
    ax.contourf(K1, K3, lag.astype(float), levels=[0.5, 1.5], colors=["#c7e9c0"])
    ax.contourf(K1, K3, ddl.astype(float), levels=[0.5, 1.5], colors=["#9ecae1"])
    ax.plot([-1, 1], [-1, 1], color="0.5", lw=0.8)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.axvline(0, color="0.5", lw=0.8)
    handles = [Patch(facecolor="#c7e9c0", label="Lagrange region"),
               Patch(facecolor="#9ecae1", label="DeBra–Delp region")]
    ok = df[df["status"] == "ok"]
    for v, grp in ok.groupby("verdict"):
        h = ax.scatter(grp["k1"], grp["k3"], s=14, color=VERDICT_COLORS.get(v, "k"),
                       edgecolors="k", linewidths=0.3, label=_VERDICT_TEXT.get(v, v), zorder=3)
        handles.append(h)
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_aspect("equal")
    ax.set_xlabel("$k_1 = (I_2 - I_3)/I_1$")
    ax.set_ylabel("$k_3 = (I_2 - I_1)/I_3$")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False, title="sweep points: verdict", title_fontsize=8)
    return ax


def eigenvalue_plane(modes, color_by: str, ax=None, log_color: bool | None = None):
    """Eigenvalues (Re / w_c, Im / w_c) of every point, coloured by a swept parameter.

    The real axis is symmetric-logarithmic (weakly damped attitude modes sit at 1e-6 w_c next
    to tether modes at 1e-1 w_c).

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.colors import LogNorm, Normalize

    ax = _new_ax(ax)
    wc = modes["frequency_rad_s"] / modes["frequency_per_wc"]
    wc = wc.where(np.isfinite(wc)).bfill().ffill()
    re = (modes["growth_rate_rad_s"] / wc).to_numpy(float)
    im = modes["frequency_per_wc"].to_numpy(float)
    c = modes[color_by].to_numpy(float)
    log_color = _is_log(c) if log_color is None else log_color
    norm = LogNorm(c.min(), c.max()) if log_color else Normalize(c.min(), c.max())
    sc = ax.scatter(np.concatenate([re, re]), np.concatenate([im, -im]),
                    c=np.concatenate([c, c]), norm=norm, cmap="viridis", s=6)
    finite = np.abs(re[np.isfinite(re) & (re != 0)])
    lin = max(float(np.min(finite)), 1e-12) if len(finite) else 1e-6
    ax.set_xscale("symlog", linthresh=lin)
    ax.axvline(0, color="0.5", lw=0.8)
    ax.set_xlabel("Re $\\lambda$ / $w_c$ (symmetric log)")
    ax.set_ylabel("Im $\\lambda$ / $w_c$")
    ax.figure.colorbar(sc, ax=ax, label=axis_label(color_by))
    return ax


# ------------------------------------------------------------------------------------------
# the chart kinds: one entry each
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChartData:
    """What a chart kind's drawing function gets: the tables and the chosen axes.

    ``points`` is the points table, ``modes`` the modes table (each None when the kind does
    not draw it), ``x`` and ``y`` the axis columns (``y`` None when not given), ``logs`` the
    log flag of each axis column (None: decide from the values).
    """

    points: Any
    modes: Any
    x: str
    y: str | None
    logs: Mapping[str, bool | None]


@dataclass(frozen=True)
class ChartKind:
    """One kind of chart :func:`save_chart` draws.

    Attributes
    ----------
    name : str
        Its name: ``chart_kind`` in a sweep file, ``--kind`` on the command line.
    draw : callable
        ``draw(figure, data: ChartData) -> Axes``: draws the chart into a new matplotlib
        Figure; returns the Axes that takes the title.
    tables : tuple of str
        The tables it draws: ``"points"``, ``"modes"``.
    options : tuple of str
        The chart options it needs beyond ``x`` (which defaults to the first axis): ``"y"``
        (defaults to the second axis; an error when the sweep has one).
    figsize : (float, float)
        Figure size [inch].
    summary : str
        One line saying what it shows.

    Examples
    --------
    >>> CHARTS["map"].tables, CHARTS["map"].options
    (('points',), ('y',))
    >>> needs_modes("loci"), needs_modes("k1k3")
    (True, False)
    """

    name: str
    draw: Callable[[Any, ChartData], Any]
    tables: tuple[str, ...]
    options: tuple[str, ...]
    figsize: tuple[float, float]
    summary: str


def _draw_map(fig, data: ChartData):
    ax = fig.subplots()
    stability_map(data.points, data.x, data.y, ax=ax, logx=data.logs.get(data.x),
                  logy=data.logs.get(data.y))
    return ax


def _draw_loci(fig, data: ChartData):
    a1, a2 = fig.subplots(2, 1, sharex=True)
    loci(data.modes, data.x, ax=a1, quantity="frequency_per_wc", logx=data.logs.get(data.x))
    loci(data.modes, data.x, ax=a2, quantity="damping_ratio", logx=data.logs.get(data.x))
    a1.set_xlabel("")
    a2.get_legend().remove()
    return a1


def _draw_k1k3(fig, data: ChartData):
    ax = fig.subplots()
    k1k3_plane(data.points, ax=ax)
    return ax


def _draw_eigenvalues(fig, data: ChartData):
    ax = fig.subplots()
    eigenvalue_plane(data.modes, data.x, ax=ax, log_color=data.logs.get(data.x))
    return ax


#: The chart kinds, by name, in the order of ``--kind``'s choices.  Their names are also
#: :data:`gyricstab.model.spec.CHART_KINDS` (the model validates sweep files and cannot
#: import this module; a test holds the two equal).  A new kind is one entry here (its
#: drawing function, tables, options) and its name there.
CHARTS: Mapping[str, ChartKind] = MappingProxyType({k.name: k for k in (
    ChartKind("map", _draw_map, ("points",), ("y",), (8.0, 5.5),
              "stability map over two axes: regions by verdict, contours of max Re / w_c"),
    ChartKind("loci", _draw_loci, ("modes",), (), (8.0, 7.0),
              "mode loci over one axis: frequency / w_c and damping ratio per branch"),
    ChartKind("k1k3", _draw_k1k3, ("points",), (), (8.0, 5.5),
              "the points in the rigid body's (k1, k3) plane"),
    ChartKind("eigenvalues", _draw_eigenvalues, ("modes",), (), (8.0, 5.5),
              "eigenvalues in the complex plane, coloured by the first axis"),
)})


def needs_modes(kind: str) -> bool:
    """Whether the chart kind ``kind`` draws the modes table.

    Examples
    --------
    >>> [k for k in CHARTS if needs_modes(k)]
    ['loci', 'eigenvalues']
    """
    return "modes" in _chart_kind(kind).tables


def _chart_kind(kind: str) -> ChartKind:
    try:
        return CHARTS[kind]
    except (KeyError, TypeError):
        from ..errors import ConfigError

        raise ConfigError(f"chart_kind = {kind!r}: expected one of {list(CHARTS)}") from None


def save_chart(df, axes, kind: str, path, modes=None, x: str | None = None,
               y: str | None = None, title: str | None = None) -> Path:
    """Draw one chart of a sweep into a PNG (used by ``gyricstab sweep --chart`` and
    ``gyricstab plot``); returns the path.

    Parameters
    ----------
    df : pandas.DataFrame
        The points table.
    axes : sequence of Axis
        The sweep's axes (their columns, and whether to draw them logarithmically).
    kind : str
        A chart kind: a key of :data:`CHARTS`.
    path : str or Path
        The PNG to write (atomically: a temporary file, then a rename).
    modes : pandas.DataFrame or path, optional
        The modes table, for the kinds that draw it.
    x, y : str, optional
        Axis columns (default: the first and second axes).
    title : str, optional

    Raises
    ------
    ConfigError
        An unknown kind; a map of a one-axis sweep without ``y``; no modes table for a kind
        that draws one.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import tempfile, pathlib
    >>> import gyricstab as gs
    >>> axes = [gs.Axis("orbit.rate", [0.5, 2.0]), gs.Axis("tethers.stiffness", [1e4, 3e4])]
    >>> df = gs.sweep(gs.plate_antenna(length=120.0, width=80.0), axes, progress=False)
    >>> png = save_chart(df, axes, "map", pathlib.Path(tempfile.mkdtemp()) / "map.png")
    >>> png.stat().st_size > 1000
    True
    """
    from matplotlib.figure import Figure

    from ..errors import ConfigError

    chart = _chart_kind(kind)
    cols = [a.column for a in axes]
    x = x or cols[0]
    logs = {a.column: (a.log or None) for a in axes}
    path = Path(path)
    if "y" in chart.options:
        if len(cols) < 2 and y is None:
            raise ConfigError(f"chart_kind = {kind!r} needs two axes (or --y); the sweep "
                              f"has {len(cols)}: {cols}")
        y = y or cols[1]
    mdf = None
    if "modes" in chart.tables:
        if modes is None:
            raise ConfigError(f"chart_kind = {kind!r} draws the modes table: give modes "
                              "(a modes CSV of the sweep, or its DataFrame)")
        mdf = modes if hasattr(modes, "columns") else read_sweep(modes)
    data = ChartData(points=df if "points" in chart.tables else None, modes=mdf, x=x, y=y,
                     logs=logs)
    fig = Figure(figsize=chart.figsize, layout="constrained")
    ax = chart.draw(fig, data)
    if title:
        ax.set_title(title, fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    return path
