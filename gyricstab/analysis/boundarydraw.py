"""A traced boundary curve drawn on a chart.

One job: :func:`draw_boundary` draws the DataFrame of a traced boundary
(:func:`~gyricstab.boundary` with ``along``) on matplotlib Axes, over a stability map or
alone.  It imports no other module of the package, so that the charts
(:mod:`gyricstab.analysis.plotting`) can use it.
"""

from __future__ import annotations

__all__ = ["draw_boundary"]


def draw_boundary(curve, ax=None, *, x: str | None = None, y: str | None = None,
                  color: str = "k", label: str | None = "boundary"):
    """Draw a traced boundary (the DataFrame of :func:`boundary` with ``along``) on ``ax``.

    Each branch is a line; refined points are joined, bracketed ones drawn as vertical bars
    over their bracket.  The default axes are the curve's own: ``x`` the second parameter
    (``attrs["along"]``), ``y`` the traced one (``attrs["path"]``); a stability map drawn with
    the two the other way round passes ``x`` and ``y`` to match.

    Parameters
    ----------
    curve : pandas.DataFrame
    ax : matplotlib Axes, optional
        New Axes when None.
    x, y : str, optional
        Columns for the horizontal and vertical axes.
    color : str
    label : str or None
        Legend label of the first branch.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> import gyricstab as gs
    >>> df = gs.boundary(gs.plate_antenna(length=120.0, width=80.0), "tethers.length",
    ...                  (80.0, 150.0), along=("orbit.rate", np.linspace(0.5, 2.0, 4)))
    >>> ax = draw_boundary(df)
    >>> ax.get_xlabel(), ax.get_ylabel(), len(ax.lines)
    ('orbit.rate', 'tethers.length', 1)
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    x = x or curve.attrs.get("along")
    y = y or curve.attrs.get("path")
    path = curve.attrs.get("path")
    first = True
    for _, grp in curve.groupby("branch", sort=True):
        ok = grp[grp["status"] == "refined"]
        ax.plot(ok[x], ok[y], "-", color=color, lw=1.5, label=label if first else None)
        first = False
        br = grp[grp["status"] == "bracketed"]
        for _, row in br.iterrows():
            if x == path:
                ax.plot([row["lo"], row["hi"]], [row[y]] * 2, "-", color=color, lw=3)
            else:
                ax.plot([row[x]] * 2, [row["lo"], row["hi"]], "-", color=color, lw=3)
    if not ax.get_xlabel():
        ax.set_xlabel(x)
    if not ax.get_ylabel():
        ax.set_ylabel(y)
    return ax
