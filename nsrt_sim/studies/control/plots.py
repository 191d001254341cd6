"""PNG plots of the control study: the vertex and orientation tracking errors against time,
one curve per feed-forward variant, one figure per motion (matplotlib, Agg backend; the
study's arrays in, path out)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from nsrt_sim.results.plots import _save, plt


def error_vs_time(path: str | Path, series: Mapping[str, tuple[np.ndarray, ...]],
                  title: str) -> Path:
    """Vertex error (um, log scale) and orientation error (urad, log scale) against time.

    Parameters
    ----------
    path : output PNG
    series : variant -> (t (N,) s, vertex error (N,) um, orientation error (N,) urad)
    title : the figure's title (the motion)
    """
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7), sharex=True,
                                 constrained_layout=True)
    fig.suptitle(title, fontsize=11)
    styles = ["-", "--", ":", "-."]
    for k, (variant, (t, ev, eo)) in enumerate(series.items()):
        kw = {"ls": styles[k % 4], "lw": 1.0, "color": f"C{k % 10}", "label": variant}
        # a zero error (a sample exactly on the command) cannot be drawn on a log axis
        a1.plot(t, np.maximum(ev, 1e-6), **kw)
        a2.plot(t, np.maximum(eo, 1e-6), **kw)
    a1.set_ylabel("vertex error (um)")
    a2.set_ylabel("orientation error (urad)")
    a2.set_xlabel("time t (s)")
    for a in (a1, a2):
        a.set_yscale("log")
        a.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=7, ncol=3, loc="best")
    return _save(fig, path)
