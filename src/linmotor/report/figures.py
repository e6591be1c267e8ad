"""Figures in the papers' style: tracking error in um against time, one panel per controller."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..files import atomic_write, file_stem  # noqa: E402


def error_panels(results: list, title: str, window=None, signal: str = "e", sharex: bool = True):
    """One panel per result (tracking error [um] vs time [s]), the same error scale for all.

    ``window=(t0, t1)`` magnifies a time window; ``window="constant_speed"`` (a window name)
    shows each result's first window of that name. ``sharex=False`` gives each run its own
    time axis (runs of different durations).
    """
    n = len(results)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.6), sharex=sharex, sharey=True, squeeze=False)
    lim = 0.0
    for ax, r in zip(axes[:, 0], results):
        t, e = r.t, getattr(r, signal) * 1e6
        w = r.windows[window][0] if isinstance(window, str) and r.windows.get(window) else window
        if isinstance(w, tuple):
            m = (t >= w[0]) & (t <= w[1])
            t, e = t[m], e[m]
        ax.plot(t, e, lw=0.6)
        lim = max(lim, float(np.max(np.abs(e))) if e.size else 0.0)
        ax.set_title(r.info.label, fontsize=9)
        ax.set_ylabel("e [µm]")
        ax.grid(True, alpha=0.3)
    lim = lim or 1.0  # an error that is zero all along (e.g. a run that ends before the first move)
    axes[0, 0].set_ylim(-1.05 * lim, 1.05 * lim)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def save(fig, out_dir, stem: str) -> Path:
    """Write ``stem``.png and ``stem``.svg into out_dir (each atomically); return the PNG path.

    Every figure file name has one style: lower case, words joined by ``_``
    (``dcarc_case2_payload_error.png``); ``stem`` is brought to it.
    """
    out = Path(out_dir)
    stem = file_stem(stem)
    import warnings

    for ext, kw in (("png", {"dpi": 120}), ("svg", {})):
        with atomic_write(out / f"{stem}.{ext}", "wb") as f, warnings.catch_warnings():
            # a name with characters the font lacks is drawn with boxes, not a warning per glyph
            warnings.filterwarnings("ignore", message="Glyph .* missing from", category=UserWarning)
            fig.savefig(f, format=ext, **kw)
    plt.close(fig)
    return out / f"{stem}.png"
