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
>>> from matplotlib.figure import Figure  # not pyplot: nothing left open
>>> ax = stability_map(df, "orbit.rate", "tethers.stiffness", ax=Figure().subplots())
>>> ax.get_xlabel(), ax.get_ylabel()
('orbit rate $w_c$ [rad/s]', 'tether stiffness $k$ [N/m] (body tethers)')
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ..model.files import atomic_path
from .palette import OKABE_ITO, VERDICT_COLORS, VERDICT_TEXT
from .sweepio import read_sweep

__all__ = [
    "CHARTS",
    "OKABE_ITO",
    "SLOW_ORBITS",
    "VERDICT_COLORS",
    "ChartData",
    "ChartKind",
    "axis_label",
    "branch_labels",
    "efold_orbits",
    "eigenvalue_plane",
    "k1k3_plane",
    "loci",
    "map_categories",
    "needs_modes",
    "save_chart",
    "stability_map",
]

#: Verdicts that, on a map, may exist only on a line (a degenerate design such as a square
#: plate): drawn as a line, not as a band one grid cell wide.
_LINE_VERDICTS = ("drift", "stable")
#: Default of the slow-damping shade: asymptotically stable points whose slowest mode needs
#: more than this many orbits to decay by a factor e.
SLOW_ORBITS = 100.0
_FONT = 9  # legend and label size [pt] at the charts' 120 dpi
_LABELS = {
    "orbit.rate": "orbit rate $w_c$ [rad/s]",
    "orbit.altitude": "orbit altitude [km]",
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
    "preset.altitude": "orbit altitude [km]",
    "preset.pitch_ratio": "pitch inertia ratio $k_p = (I_1 - I_3) / I_2$",
}
#: Columns stored in SI but read in other units on a chart: (factor to the shown unit).  The
#: data stay in SI (so that boundary curves drawn on the same Axes line up); only the tick
#: labels are scaled.
_SHOWN_SCALE = {"orbit.altitude": 1e-3, "preset.altitude": 1e-3}


def axis_label(column: str) -> str:
    """Axis label with units for a sweep column (a parameter path, or ``scale:<path>``).

    ``tethers.*`` are the body tethers (the P1-P2 tether is ``tether_P1P2.*``); an altitude
    is labelled in km (:func:`stability_map` scales its tick labels to match).

    Examples
    --------
    >>> axis_label("tethers[3].length")
    'tether unstrained length [m] (tethers[3])'
    >>> axis_label("scale:tethers.stiffness")
    'tether stiffness $k$ (x base value) (body tethers)'
    >>> axis_label("tether_P1P2.damping"), axis_label("orbit.altitude")
    ('tether damping $d$ [N s/m] (P1-P2 tether)', 'orbit altitude [km]')
    """
    scale = column.startswith("scale:")
    path = column.removeprefix("scale:")
    if path in _LABELS:
        text = _LABELS[path]
        where = ""
    else:
        head, _, attr = path.rpartition(".")
        text = _LABELS.get(attr, path)
        where = "" if text == path else (" (body tethers)" if head == "tethers" else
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


def _index_to_data(v: np.ndarray, log: bool):
    """Map fractional grid indices (-0.5 .. n-0.5) to data values, linear in log for a log
    axis, the end cells half a spacing wide."""
    edges = _edges(v, log)
    t_edges = np.log(edges) if log else edges
    t = np.log(v) if log else v
    nodes = np.concatenate([[-0.5], np.arange(len(v), dtype=float), [len(v) - 0.5]])
    vals = np.concatenate([[t_edges[0]], t, [t_edges[-1]]])

    def f(u):
        out = np.interp(u, nodes, vals)
        return np.exp(out) if log else out

    return f


def _new_ax(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    return ax


def _no_equilibrium(df) -> np.ndarray:
    """Rows without an equilibrium: status ``no_equilibrium``, or (a CSV written before that
    status existed) an error row whose message is a slack tether or a failed equilibrium."""
    n = len(df)
    status = df["status"].astype(str).to_numpy() if "status" in df else np.full(n, "ok")
    verdict = df["verdict"].astype(str).to_numpy()
    hit = (status == "no_equilibrium") | (verdict == "no_equilibrium")
    if "message" in df:
        msg = df["message"].fillna("").astype(str)
        old = msg.str.startswith(("SlackTetherError", "EquilibriumError")).to_numpy()
        hit |= (status == "error") & old
    return hit


def efold_orbits(df) -> np.ndarray:
    """The slowest e-folding time of each point, in orbits.

    The sweep's ``efold_orbits`` column where there is one; else (a CSV from before it)
    ``1 / (2 pi |max Re| / w_c)`` from ``max_real_per_wc``, which is the same number: an
    orbit lasts ``2 pi / w_c``.  NaN where there is no verdict, inf where the largest real
    part is zero.

    Examples
    --------
    >>> import pandas as pd
    >>> efold_orbits(pd.DataFrame({"max_real_per_wc": [-1e-3, -0.5, 0.0]})).round(3)
    array([159.155,   0.318,     inf])
    """
    if "efold_orbits" in df:
        return df["efold_orbits"].to_numpy(float)
    re = np.abs(df["max_real_per_wc"].to_numpy(float))
    with np.errstate(divide="ignore"):
        return 1.0 / (2.0 * np.pi * re)


def map_categories(df, slow_orbits: float | None = SLOW_ORBITS) -> np.ndarray:
    """The region of each point of a stability map: a key of :data:`VERDICT_COLORS`.

    The verdict, except ``slow`` for an asymptotically stable point damped slower than
    ``slow_orbits`` orbits (None: never), and the status for the points without a verdict
    (``no_equilibrium``, ``folded``, ``error``).  Works on sweep tables with or without the
    ``status`` and ``efold_orbits`` columns (older CSVs).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"verdict": ["asymptotically_stable"] * 2 + ["error", "unstable"],
    ...                    "max_real_per_wc": [-1e-5, -0.1, np.nan, 0.2],
    ...                    "status": ["ok", "ok", "no_equilibrium", "ok"]})
    >>> map_categories(df).tolist()
    ['slow', 'asymptotically_stable', 'no_equilibrium', 'unstable']
    """
    verdict = df["verdict"].astype(str).to_numpy()
    status = df["status"].astype(str).to_numpy() if "status" in df else np.full(len(df), "ok")
    cat = np.where(np.isin(verdict, list(VERDICT_COLORS)), verdict, "error").astype(object)
    if slow_orbits is not None:
        with np.errstate(invalid="ignore"):
            slow = (cat == "asymptotically_stable") & (efold_orbits(df) > slow_orbits)
        cat[slow] = "slow"
    cat[status == "folded"] = "folded"
    cat[(status == "error") | (verdict == "error")] = "error"
    cat[_no_equilibrium(df)] = "no_equilibrium"
    return cat.astype(str)


def _line_cells(code: np.ndarray, k: int, axis: int) -> np.ndarray:
    """Cells of category ``k`` whose both neighbours along ``axis`` are of another one."""
    m = code == k
    if m.shape[axis] < 3:
        return np.zeros_like(m)
    pad = np.zeros_like(m).take([0], axis=axis)
    before = np.concatenate([pad, m.take(range(m.shape[axis] - 1), axis=axis)], axis=axis)
    after = np.concatenate([m.take(range(1, m.shape[axis]), axis=axis), pad], axis=axis)
    return m & ~before & ~after


def _runs(mask_1d: np.ndarray):
    idx = np.flatnonzero(mask_1d)
    if not len(idx):
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    stops = np.concatenate([idx[breaks], [idx[-1]]])
    return list(zip(starts, stops, strict=True))


def _plain_log_ticks(axis, values) -> None:
    """Plain numbers (20, 50, 100, not 2 x 10^1) on a log axis spanning few decades."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    v = np.asarray(values, dtype=float)
    if np.log10(v.max() / v.min()) > 3.0:
        return
    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda t, _: f"{t:g}"))
    axis.set_minor_formatter(NullFormatter())


def _scaled_ticks(axis, factor: float) -> None:
    from matplotlib.ticker import FuncFormatter

    axis.set_major_formatter(FuncFormatter(lambda t, _: f"{t * factor:g}"))


def _label_contour(ax, segs, text: str, placed: list) -> bool:
    """Put ``text`` beside (not on) the longest of a level's lines, 85 % along it; not on a
    line shorter than 60 px, nor within 40 px of a label already ``placed`` (display
    coordinates, appended to)."""
    segs = [s for s in segs if len(s) > 1]
    if not segs:
        return False
    disp = [ax.transData.transform(s) for s in segs]
    lengths = [np.sum(np.hypot(*np.diff(d, axis=0).T)) for d in disp]
    if max(lengths) < 60.0:
        return False
    d = disp[int(np.argmax(lengths))]
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(d, axis=0).T))])
    j = int(np.clip(np.searchsorted(cum, 0.85 * cum[-1]), 1, len(d) - 1))
    tangent = d[j] - d[j - 1]
    tangent = tangent / (np.hypot(*tangent) or 1.0)
    normal = np.array([-tangent[1], tangent[0]])
    if normal[1] < 0:  # above the line
        normal = -normal
    at = d[j] + 12.0 * normal
    if any(np.hypot(*(at - p)) < 40.0 for p in placed):
        return False
    placed.append(at)
    xy = ax.transData.inverted().transform(d[j])
    ax.annotate(text, xy=xy, xytext=tuple(9.0 * normal), textcoords="offset points",
                ha="center", va="center", fontsize=_FONT - 1, rotation=0,
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85),
                zorder=4)
    return True


def _decade_text(v: float) -> str:
    e = round(float(np.log10(abs(v))))
    return f"{'-' if v < 0 else ''}1e{e}"


def stability_map(df, x: str, y: str, ax=None, logx: bool | None = None,
                  logy: bool | None = None, contours: bool = True,
                  slow_orbits: float | None = SLOW_ORBITS, boundaries=None):
    """Regions by verdict over two axes, with contours of ``max_real_per_wc``.

    The regions are drawn from a smooth indicator, not as grid cells: each category's
    indicator (1 at its points, 0 elsewhere) is interpolated bilinearly onto a grid a few
    times finer, and every fine cell takes the category with the largest value, so a
    boundary runs between the sweep points instead of along cell edges.  A drift or an
    undamped ("stable") verdict found only on one grid line, with other verdicts on both
    sides (a square plate on an aspect-ratio axis), exists only on that line: it is drawn as
    a line, and the regions beside it are continued up to it.

    Parameters
    ----------
    df : pandas.DataFrame
        A grid sweep (:func:`gyricstab.analysis.sweep.sweep`), or its CSV read back; the
        ``status`` and ``efold_orbits`` columns are used where present.
    x, y : str
        Axis columns.
    ax : matplotlib Axes, optional
    logx, logy : bool, optional
        Logarithmic axes (default: when the values are geometrically spaced).
    contours : bool
        Draw contours of the largest real part / w_c at whole decades: solid where > 0
        (growth), dashed where < 0 (decay), each labelled beside its line.
    slow_orbits : float or None
        Shade asymptotically stable points whose slowest mode needs more than this many
        orbits to decay by a factor e apart ("damped slower than N orbits"); None: do not.
    boundaries : sequence of pandas.DataFrame, optional
        Traced boundary curves (:func:`gyricstab.boundary` with ``along``) drawn over the map
        with :func:`gyricstab.analysis.boundary.draw_boundary`, on this map's axes.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import pandas as pd
    >>> g = pd.DataFrame([(a, b) for a in (0.8, 0.9, 1.0, 1.1, 1.2) for b in (1.0, 2.0, 3.0)],
    ...                  columns=["a", "b"])
    >>> g["verdict"] = np.where(g["a"] < 1.0, "unstable",
    ...                         np.where(g["a"] == 1.0, "drift", "asymptotically_stable"))
    >>> g["max_real_per_wc"] = np.where(g["a"] < 1.0, 0.1, -0.1)
    >>> from matplotlib.figure import Figure
    >>> ax = stability_map(g, "a", "b", ax=Figure().subplots())
    >>> [t.get_text() for t in ax.get_legend().get_texts()][:3]
    ['asymptotically stable', 'drift (Jordan block)\\non a line only', 'unstable']
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from scipy.ndimage import gaussian_filter, map_coordinates

    ax = _new_ax(ax)
    xs = np.unique(df[x].to_numpy(float))
    ys = np.unique(df[y].to_numpy(float))
    logx = _is_log(xs) if logx is None else logx
    logy = _is_log(ys) if logy is None else logy
    names = list(VERDICT_COLORS)
    cats = map_categories(df, slow_orbits)
    ix = np.searchsorted(xs, df[x].to_numpy(float))
    iy = np.searchsorted(ys, df[y].to_numpy(float))
    code = np.full((len(ys), len(xs)), -1)
    code[iy, ix] = [names.index(c) for c in cats]
    zre = np.full((len(ys), len(xs)), np.nan)
    zre[iy, ix] = df["max_real_per_wc"].to_numpy(float)
    # a stable (undamped) or drifting point's largest real part is zero by its verdict: what
    # the column holds there is rounding, and its contours would draw noise
    zero = df["verdict"].astype(str).isin(["stable", "drift"]).to_numpy()
    zre[iy[zero], ix[zero]] = np.nan
    fx, fy = _index_to_data(xs, logx), _index_to_data(ys, logy)

    # drift / undamped verdicts on one grid line only: lines, not bands
    line_v = {k: _line_cells(code, names.index(k), 1) for k in _LINE_VERDICTS}
    line_h = {k: _line_cells(code, names.index(k), 0) & ~line_v[k] for k in _LINE_VERDICTS}
    weight = (code >= 0).astype(float)
    for k in _LINE_VERDICTS:
        weight[line_v[k] | line_h[k]] = 0.0

    # the smooth-indicator fill, on a grid `f` times finer (fine cells never sit on a node)
    f = int(np.clip(480 // max(len(xs), len(ys)), 1, 16))
    ux = -0.5 + (np.arange(len(xs) * f) + 0.5) / f
    uy = -0.5 + (np.arange(len(ys) * f) + 0.5) / f
    UY, UX = np.meshgrid(uy, ux, indexing="ij")
    coords = np.array([UY, UX])
    # a Gaussian of 0.6 grid spacings smooths the staircase of a diagonal boundary into a
    # line, and keeps a band two points wide
    sigma = 0.6 * f

    def smooth(z):
        return gaussian_filter(map_coordinates(z, coords, order=1, mode="nearest"), sigma,
                               mode="nearest")

    wfine = smooth(weight)
    present = [k for k in range(len(names)) if np.any((code == k) & (weight > 0))]
    fill = np.full(UX.shape, np.nan)
    if present:
        score = np.array([smooth((code == k) * weight) for k in present])
        fill = np.asarray(present, dtype=float)[np.argmax(score, axis=0)]
        fill[wfine <= 1e-12] = np.nan
    ex = fx(-0.5 + np.arange(len(xs) * f + 1) / f)
    ey = fy(-0.5 + np.arange(len(ys) * f + 1) / f)
    cmap = ListedColormap([VERDICT_COLORS[n] for n in names])
    ax.pcolormesh(ex, ey, fill, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5,
                  shading="flat", rasterized=True)
    ax.set_xlim(ex[0], ex[-1])
    ax.set_ylim(ey[0], ey[-1])
    if logx:
        ax.set_xscale("log")
        _plain_log_ticks(ax.xaxis, ex)
    if logy:
        ax.set_yscale("log")
        _plain_log_ticks(ax.yaxis, ey)
    if x in _SHOWN_SCALE:
        _scaled_ticks(ax.xaxis, _SHOWN_SCALE[x])
    if y in _SHOWN_SCALE:
        _scaled_ticks(ax.yaxis, _SHOWN_SCALE[y])

    text = {k: v.format(n=slow_orbits or 0) if k == "slow" else v
            for k, v in VERDICT_TEXT.items()}
    shown = set(cats)
    handles = []
    for k in names:
        if k not in shown:
            continue
        kk = names.index(k)
        if k in _LINE_VERDICTS and not np.any((code == kk) & (weight > 0)):
            runs = [(a, b) for i in range(len(xs)) for a, b in _runs(line_v[k][:, i])]
            if np.any(line_h[k]) or any(b > a or len(ys) == 1 for a, b in runs):
                handles.append(Line2D([], [], color=VERDICT_COLORS[k], lw=3.0,
                                      label=text[k] + "\non a line only"))
            if len(ys) > 1 and any(a == b for a, b in runs):
                handles.append(Line2D([], [], color=VERDICT_COLORS[k], marker="D", mec="k",
                                      mew=0.6, ms=6, ls="none",
                                      label=text[k] + "\nat single points"))
        else:
            handles.append(Patch(facecolor=VERDICT_COLORS[k], label=text[k]))
    for k in _LINE_VERDICTS:
        c = VERDICT_COLORS[k]
        for i in range(len(xs)):
            for a, b in _runs(line_v[k][:, i]):
                if a == b and len(ys) > 1:  # alone on both lines: a point
                    ax.plot([xs[i]], [ys[a]], "D", color=c, mec="k", mew=0.6, ms=6,
                            zorder=3)
                    continue
                ax.plot([xs[i]] * 2, [fy(a - 0.5), fy(b + 0.5)], color=c, lw=3.0,
                        solid_capstyle="butt", zorder=3)
        for j in range(len(ys)):
            for a, b in _runs(line_h[k][j, :]):
                ax.plot([fx(a - 0.5), fx(b + 0.5)], [ys[j]] * 2, color=c, lw=3.0,
                        solid_capstyle="butt", zorder=3)

    if "status" in df:
        lim = (df["status"].astype(str) == "precision_limited").to_numpy()
        if lim.any():
            ax.scatter(df[x].to_numpy(float)[lim], df[y].to_numpy(float)[lim], marker="x",
                       s=12, color="k", lw=0.8, zorder=4)
            handles.append(Line2D([], [], color="k", marker="x", ls="none", ms=5,
                                  label="precision limited\n(the message says why)"))

    if contours and len(xs) > 1 and len(ys) > 1 and np.isfinite(zre).sum() > 3:
        X, Y = np.meshgrid(xs, ys)
        drawn = False
        placed: list = []
        for sign, style in ((1.0, "solid"), (-1.0, "dashed")):
            with np.errstate(divide="ignore", invalid="ignore"):
                lg = np.where(np.isfinite(zre) & (sign * zre > 0), np.log10(sign * zre),
                              np.nan)
            good = lg[np.isfinite(lg)]
            if len(good) < 2 or good.max() - good.min() < 1e-9:
                continue
            dec = np.arange(np.ceil(good.min()), np.floor(good.max()) + 1)
            if len(dec) > 4:
                dec = dec[:: int(np.ceil(len(dec) / 4))]
            if not len(dec):
                continue
            cs = ax.contour(X, Y, np.ma.masked_invalid(lg), levels=dec, colors="k",
                            linestyles=style, linewidths=0.9, zorder=3)
            for level, segs in zip(cs.levels, cs.allsegs, strict=True):
                if any(len(s) > 1 for s in segs):
                    _label_contour(ax, segs, _decade_text(sign * 10.0 ** level), placed)
                    drawn = True
        if drawn:
            handles += [Line2D([], [], color="k", lw=0.9,
                               label="max Re $\\lambda$ / $w_c$ > 0\n(contours at decades)"),
                        Line2D([], [], color="k", lw=0.9, ls="--",
                               label="max Re $\\lambda$ / $w_c$ < 0\n(contours at decades)")]
    if boundaries:
        from .boundary import draw_boundary

        for i, curve in enumerate(boundaries):
            draw_boundary(curve, ax=ax, x=x, y=y, color="k",
                          label="boundary (traced)" if i == 0 else None)
        handles.append(Line2D([], [], color="k", lw=1.5, label="boundary (traced)"))
    ax.set_xlabel(axis_label(x), fontsize=_FONT + 1)
    ax.set_ylabel(axis_label(y), fontsize=_FONT + 1)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=_FONT,
              title="verdict", title_fontsize=_FONT, frameon=False)
    return ax


def branch_labels(modes) -> dict:
    """One distinct legend label per tracked branch of a modes table.

    A branch is called by its most frequent mode label; where two branches share one, the
    branch present at most points keeps it and the others get a number after it (``P1
    axial``, ``P1 axial (2)``; equal counts: by mean frequency), so that the legend has one
    entry per branch and no two alike.

    Examples
    --------
    >>> import pandas as pd
    >>> m = pd.DataFrame({"branch": [0, 1, 2, 0, 1, 2, 1],
    ...                   "label": ["yaw", "P1 axial", "P1 axial"] * 2 + ["P1 axial"],
    ...                   "frequency_per_wc": [0.6, 20, 23, 0.6, 20, 23, 20]})
    >>> branch_labels(m)
    {0: 'yaw', 1: 'P1 axial', 2: 'P1 axial (2)'}
    """
    top = modes.groupby("branch")["label"].agg(lambda s: s.value_counts().index[0])
    freq = modes.groupby("branch")["frequency_per_wc"].mean()
    count = modes.groupby("branch").size()
    out = {}
    for label, grp in top.groupby(top):
        bs = sorted(grp.index, key=lambda b: (-count[b], freq[b], b))
        for r, b in enumerate(bs):
            out[b] = label if r == 0 else f"{label} ({r + 1})"
    return {b: out[b] for b in sorted(out)}


def _branch_styles(n: int) -> list:
    """``n`` distinct (colour, line style) pairs: the Okabe-Ito colours (black last),
    solid, then dashed, then dotted."""
    styles = ("-", "--", ":", "-.")
    return [(OKABE_ITO[i % len(OKABE_ITO)], styles[(i // len(OKABE_ITO)) % len(styles)])
            for i in range(n)]


def loci(modes, x: str, ax=None, quantity: str = "frequency_per_wc", logx: bool | None = None,
         logy: bool | None = None, min_points: int = 2, legend: bool = True):
    """Mode loci over one axis: one line per tracked branch, each its own colour and style.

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
    legend : bool
        One legend entry per branch (:func:`branch_labels`).

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _new_ax(ax)
    labels = branch_labels(modes)
    style = dict(zip(labels, _branch_styles(len(labels)), strict=True))
    yv = modes[quantity].to_numpy(float)
    logy = (quantity == "damping_ratio" and np.all(yv[np.isfinite(yv)] > 0)) \
        if logy is None else logy
    from matplotlib.lines import Line2D

    handles = []
    for b, grp in modes.groupby("branch"):
        g = grp.sort_values(x)
        color, ls = style[b]
        line = ls if len(g) >= min_points else "none"
        ax.plot(g[x], g[quantity], linestyle=line, marker=".", ms=2.5, lw=1.4, color=color)
        handles.append(Line2D([], [], color=color, ls=ls, lw=1.8, label=labels[b]))
    logx = _is_log(modes[x]) if logx is None else logx
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    if legend:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize=_FONT, frameon=False, title="mode (dominant coordinate)",
                  title_fontsize=_FONT)
    ax.set_xlabel(axis_label(x), fontsize=_FONT + 1)
    ax.set_ylabel({"frequency_per_wc": "frequency / $w_c$",
                   "frequency_rad_s": "frequency [rad/s]",
                   "damping_ratio": "damping ratio $\\zeta$",
                   "growth_rate_rad_s": "growth rate Re $\\lambda$ [rad/s]"}.get(quantity,
                                                                                  quantity),
                  fontsize=_FONT + 1)
    return ax


def _lagrange_debra_delp(k1, k3):
    """Masks of the Lagrange and DeBra–Delp regions of the rigid gravity-gradient body."""
    pitch = k1 > k3
    a = 1.0 + 3.0 * k1 + k1 * k3
    rollyaw = (a > 0) & (k1 * k3 > 0) & (a * a > 16.0 * k1 * k3)
    return pitch & (k3 > 0), pitch & rollyaw & (k1 < 0)


_MARKERS = {"asymptotically_stable": "o", "slow": "o", "stable": "s", "drift": "D",
            "unstable": "^"}


def k1k3_plane(df, ax=None, slow_orbits: float | None = SLOW_ORBITS):
    """The (k1, k3) plane of the rigid gravity-gradient body, with the sweep's points.

    ``k1 = (I2 - I3)/I1``, ``k3 = (I2 - I1)/I3`` of the system inertia at each point; the
    Lagrange region (``k1 > k3 > 0``: I2 > I1 > I3) and the DeBra–Delp region (k1, k3 < 0
    with the roll–yaw conditions) are where a rigid body with the same inertia is stable.
    They are hatched in greys, so that the points, coloured and shaped by verdict (the map's
    colours), stand out.  Where points of different verdicts fall on the same (k1, k3), the
    verdict groups are drawn a few points apart vertically so that each stays visible.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import pandas as pd
    >>> df = pd.DataFrame({"k1": [0.5, 0.5], "k3": [0.2, 0.2], "status": ["ok", "ok"],
    ...                    "verdict": ["asymptotically_stable", "unstable"],
    ...                    "max_real_per_wc": [-0.1, 0.1]})
    >>> from matplotlib.figure import Figure
    >>> ax = k1k3_plane(df, ax=Figure().subplots())
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['Lagrange region', 'DeBra–Delp region', 'asymptotically stable', 'unstable']
    >>> ax.get_legend().get_title().get_text()
    'sweep points (verdicts offset 5 pt\\nwhere they coincide)'
    """
    from matplotlib.patches import Patch
    from matplotlib.transforms import offset_copy

    ax = _new_ax(ax)
    g = np.linspace(-1.0, 1.0, 801)
    K1, K3 = np.meshgrid(g, g)
    lag, ddl = _lagrange_debra_delp(K1, K3)
    regions = (("Lagrange region", lag, "#E4E4E4", "////"),
               ("DeBra–Delp region", ddl, "#F2F2F2", "\\\\"))
    handles = []
    for label, mask, face, hatch in regions:
        cs = ax.contourf(K1, K3, mask.astype(float), levels=[0.5, 1.5], colors=[face],
                         hatches=[hatch])
        cs.set_edgecolor("#9A9A9A")
        handles.append(Patch(facecolor=face, edgecolor="#9A9A9A", hatch=hatch, label=label))
    ax.plot([-1, 1], [-1, 1], color="0.5", lw=0.8)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.axvline(0, color="0.5", lw=0.8)
    has = df["verdict"].astype(str).isin(list(_MARKERS)).to_numpy().copy()
    if "status" in df:
        has &= df["status"].astype(str).isin(["ok", "precision_limited"]).to_numpy()
    pts = df[has]
    cats = map_categories(pts, slow_orbits)
    present = [k for k in _MARKERS if k in set(cats)]
    key = np.round(pts[["k1", "k3"]].to_numpy(float), 3)
    sets = [{tuple(r) for r in key[cats == k]} for k in present]
    coincide = any(a & b for i, a in enumerate(sets) for b in sets[i + 1:])
    text = {k: v.format(n=slow_orbits or 0) if k == "slow" else v
            for k, v in VERDICT_TEXT.items()}
    for i, k in enumerate(present):
        dy = 5.0 * (i - (len(present) - 1) / 2.0) if coincide else 0.0
        tr = offset_copy(ax.transData, fig=ax.figure, x=0.0, y=dy, units="points")
        sel = cats == k
        h = ax.scatter(pts["k1"].to_numpy(float)[sel], pts["k3"].to_numpy(float)[sel],
                       s=30, marker=_MARKERS[k], color=VERDICT_COLORS[k], edgecolors="k",
                       linewidths=0.6, label=text[k], zorder=3, transform=tr)
        handles.append(h)
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_aspect("equal")
    ax.set_xlabel("$k_1 = (I_2 - I_3)/I_1$", fontsize=_FONT + 1)
    ax.set_ylabel("$k_3 = (I_2 - I_1)/I_3$", fontsize=_FONT + 1)
    title = "sweep points (verdicts offset 5 pt\nwhere they coincide)" if coincide \
        else "sweep points: verdict"
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=_FONT,
              frameon=False, title=title, title_fontsize=_FONT)
    return ax


def _thin_symlog_ticks(ax, values, most: int = 7) -> None:
    """At most ``most`` decades labelled on a symmetric-log axis (0 always), so that the
    labels do not run into each other."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return
    lo, hi = float(np.min(v)), float(np.max(v))
    lin = ax.xaxis.get_transform().linthresh
    ticks = [0.0]
    for sign, end in ((-1.0, -lo), (1.0, hi)):
        if end > lin:
            dec = np.arange(np.ceil(np.log10(lin)), np.floor(np.log10(end)) + 1)
            ticks += [sign * 10.0 ** d for d in dec]
    ticks = sorted(ticks)
    step = int(np.ceil(len(ticks) / most))
    keep = ticks[::-1][::step][::-1] if hi <= lin else ticks[::step]
    if 0.0 not in keep:
        keep = sorted([*keep, 0.0])
    ax.xaxis.set_major_locator(FixedLocator(keep))
    ax.xaxis.set_minor_locator(NullLocator())

    def fmt(t, _):
        if t == 0:
            return "0"
        return f"{'-' if t < 0 else ''}$10^{{{round(float(np.log10(abs(t))))}}}$"

    ax.xaxis.set_major_formatter(FuncFormatter(fmt))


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
    _thin_symlog_ticks(ax, re)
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
    log flag of each axis column (None: decide from the values), ``boundaries`` traced
    boundary curves to draw over a map, ``slow_orbits`` the slow-damping shade's number of
    orbits (None: no shade).
    """

    points: Any
    modes: Any
    x: str
    y: str | None
    logs: Mapping[str, bool | None]
    boundaries: Any = None
    slow_orbits: float | None = SLOW_ORBITS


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
    title : str
        The chart's title made from the one given (``{title}``), so that two kinds drawn from
        the same sweep are told apart.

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
    title: str = "{title}"


def _draw_map(fig, data: ChartData):
    ax = fig.subplots()
    stability_map(data.points, data.x, data.y, ax=ax, logx=data.logs.get(data.x),
                  logy=data.logs.get(data.y), slow_orbits=data.slow_orbits,
                  boundaries=data.boundaries)
    return ax


def _draw_loci(fig, data: ChartData):
    a1, a2 = fig.subplots(2, 1, sharex=True)
    loci(data.modes, data.x, ax=a1, quantity="frequency_per_wc", logx=data.logs.get(data.x))
    loci(data.modes, data.x, ax=a2, quantity="damping_ratio", logx=data.logs.get(data.x),
         legend=False)
    a1.set_xlabel("")
    return a1


def _draw_k1k3(fig, data: ChartData):
    ax = fig.subplots()
    k1k3_plane(data.points, ax=ax, slow_orbits=data.slow_orbits)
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
    ChartKind("loci", _draw_loci, ("modes",), (), (8.5, 7.0),
              "mode loci over one axis: frequency / w_c and damping ratio per branch",
              "mode loci: {title}"),
    ChartKind("k1k3", _draw_k1k3, ("points",), (), (8.0, 5.5),
              "the points in the rigid body's (k1, k3) plane",
              "the points in the rigid body's (k1, k3) plane\n{title}"),
    ChartKind("eigenvalues", _draw_eigenvalues, ("modes",), (), (8.0, 5.5),
              "eigenvalues in the complex plane, coloured by the first axis",
              "eigenvalues: {title}"),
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
               y: str | None = None, title: str | None = None, boundaries=None,
               slow_orbits: float | None = SLOW_ORBITS) -> Path:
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
        Made into the kind's own title (:attr:`ChartKind.title`).
    boundaries : sequence of pandas.DataFrame, optional
        Traced boundary curves drawn over a map (:func:`stability_map`).
    slow_orbits : float or None
        The slow-damping shade of maps and (k1, k3) charts (:func:`stability_map`).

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
                     logs=logs, boundaries=boundaries, slow_orbits=slow_orbits)
    fig = Figure(figsize=chart.figsize, layout="constrained")
    ax = chart.draw(fig, data)
    if title:
        ax.set_title(chart.title.format(title=title), fontsize=_FONT + 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    return path
