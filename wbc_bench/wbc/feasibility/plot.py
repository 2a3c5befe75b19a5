"""Plots of support polygons (matplotlib)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from wbc_bench.wbc.contacts import ContactModel
from wbc_bench.wbc.feasibility.polytopes import Array, Contact
from wbc_bench.wbc.feasibility.support_polygon import SupportPolygon


# ------------------------------------------------------------------------- plot
def _contact_outline(model: ContactModel, R: Array, x: Array) -> Array | None:
    """World x-y outline (4, 2) of a rectangular contact, ``None`` for a point contact."""
    if not all(hasattr(model, k) for k in ("px_min", "px_max", "py_min", "py_max")):
        return None
    c = np.array([[model.px_min, model.py_min, 0.0], [model.px_max, model.py_min, 0.0],
                  [model.px_max, model.py_max, 0.0], [model.px_min, model.py_max, 0.0]])
    w = c @ np.asarray(R, float).T + np.asarray(x, float)
    return w[:, :2]


def plot_support_polygon(ax: Any, polygon: SupportPolygon, com_xy: ArrayLike | None = None,
                         cop_xy: ArrayLike | None = None,
                         contacts: Sequence[Contact] | None = None, *,
                         color: str = "tab:blue", label: str = "support polygon",
                         clip: float = 0.5) -> Any:
    """Draw a support polygon with CoM/CoP trajectories and contacts (cf. thesis Figs. 6.4b, 6.15c).

    Args:
        ax: a matplotlib ``Axes``.
        polygon: :class:`SupportPolygon`; an unbounded one is clipped to a box
            ``clip`` [m] beyond the data.
        com_xy: (N, 2) CoM ground-projection trajectory (or one (2,) point) [m].
        cop_xy: (N, 2) (combined) CoP trajectory (or one point) [m].
        contacts: ``[(model, R, x), ...]``: rectangular contacts are drawn as
            their projected rectangles, point contacts as crosses.
        color, label: of the polygon.
        clip: margin of the clipping box of an unbounded polygon [m].
    Returns:
        ``ax``.
    """
    from matplotlib.patches import Polygon as _MplPolygon  # noqa: PLC0415

    pts = [polygon.vertices] if not polygon.is_empty else []
    for tr in (com_xy, cop_xy):
        if tr is not None:
            pts.append(np.atleast_2d(np.asarray(tr, float)))
    if contacts:
        for m, R, x in contacts:
            o = _contact_outline(m, np.asarray(R, float), np.asarray(x, float))
            pts.append(o if o is not None else np.asarray(x, float)[None, :2])
    allp = np.vstack(pts) if pts else np.zeros((1, 2))
    lo, hi = allp.min(axis=0) - clip, allp.max(axis=0) + clip

    verts = polygon.vertices if polygon.bounded else polygon.clipped_vertices(lo, hi)
    if verts.shape[0] >= 3:
        ax.add_patch(_MplPolygon(verts, closed=True, facecolor=color, alpha=0.15,
                                 edgecolor=color, linewidth=1.5, label=label))
    elif verts.shape[0] == 2:
        ax.plot(verts[:, 0], verts[:, 1], "-", color=color, linewidth=2, label=label)
    elif verts.shape[0] == 1:
        ax.plot(verts[:, 0], verts[:, 1], "o", color=color, label=label)
    if contacts:
        first_r = first_p = True
        for m, R, x in contacts:
            o = _contact_outline(m, np.asarray(R, float), np.asarray(x, float))
            if o is not None:
                ax.add_patch(_MplPolygon(o, closed=True, fill=False, edgecolor="0.3",
                                         linewidth=1.0, linestyle="--",
                                         label="contact area" if first_r else None))
                first_r = False
            else:
                xx = np.asarray(x, float)
                ax.plot([xx[0]], [xx[1]], "x", color="0.3", markersize=8,
                        label="point contact" if first_p else None)
                first_p = False
    for tr, c, name in ((com_xy, "tab:red", "CoM"), (cop_xy, "tab:green", "CoP")):
        if tr is None:
            continue
        p = np.atleast_2d(np.asarray(tr, float))
        if p.shape[0] > 1:
            ax.plot(p[:, 0], p[:, 1], "-", color=c, linewidth=1.2, label=name)
            ax.plot(p[-1:, 0], p[-1:, 1], "o", color=c, markersize=4)
        else:
            ax.plot(p[:, 0], p[:, 1], "o", color=c, label=name)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax
