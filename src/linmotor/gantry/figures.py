"""Figures of gantry runs: the XY path with the contour error magnified, and eps_c along the path."""

from __future__ import annotations

import numpy as np

from ..report.figures import plt, save

#: the magnifications the XY figure chooses from (the largest that keeps the drawn error small)
FACTORS = (1000, 500, 200, 100)


def magnification(results: list, share: float = 0.15) -> int:
    """The largest of :data:`FACTORS` at which the largest contour error is drawn at most ``share`` of the
    path's size (else the smallest)."""
    size = max(max(np.ptp(r.desired()[0]), np.ptp(r.desired()[1])) for r in results) or 1.0
    worst = max(float(np.nanmax(np.abs(r.contour()[0]))) for r in results)
    for f in FACTORS:
        if worst * f <= share * size:
            return f
    return FACTORS[-1]


def xy_figure(results: list, title: str, factor: int | None = None):
    """One panel per run: the desired path and the tool's path with its deviation from the nearest
    path point magnified ``factor`` times (stated in the title)."""
    factor = factor or magnification(results)
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n + 0.4, 3.6), squeeze=False)
    for ax, r in zip(axes[0], results):
        x, y = r.position()
        eps, near = r.contour()
        ax.plot(*r.desired(), color="0.6", lw=0.8, label="desired")
        ax.plot(near[:, 0] + factor * (x - near[:, 0]), near[:, 1] + factor * (y - near[:, 1]), lw=0.7,
                label=f"tool, error ×{factor}")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{r.controller}\nmax |ε_c| = {np.max(np.abs(eps)) * 1e6:.3g} µm", fontsize=8)
        ax.set_xlabel("x [m]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("y [m]")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"{title} (contour error magnified ×{factor})", fontsize=10)
    fig.tight_layout()
    return fig, factor


def contour_figure(results: list, title: str):
    """eps_c [µm] against the distance along the desired path [m], one line per run."""
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for r in results:
        rx, ry = r.desired()
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(rx), np.diff(ry)))))
        ax.plot(s, r.contour()[0] * 1e6, lw=0.6, label=r.controller)
    ax.set_xlabel("distance along the path [m]")
    ax.set_ylabel("ε_c [µm] (left of travel +)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def write_figures(results: list, out_dir, stem: str, title: str) -> tuple:
    """Write ``<stem>_xy`` and ``<stem>_contour`` (PNG and SVG); (xy png, contour png, factor)."""
    fig, factor = xy_figure(results, title)
    xy = save(fig, out_dir, f"{stem}_xy")
    ce = save(contour_figure(results, title), out_dir, f"{stem}_contour")
    return xy, ce, factor
