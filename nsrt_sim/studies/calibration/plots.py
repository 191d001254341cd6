"""Plots of a calibration report: residuals, singular values, vertex error before/after."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from nsrt_sim import outputs
from nsrt_sim.studies.calibration.identification import Calibration


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with outputs.atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    _figure().close(fig)
    return path


def residuals(path: str | Path, cal: Calibration) -> Path:
    """Loop-closure residuals (um) per pose and leg."""
    plt = _figure()
    fig, ax = plt.subplots(figsize=(8, 4))
    k = np.arange(1, cal.residuals.shape[0] + 1)
    if cal.registration is None:
        for i in range(6):
            ax.plot(k, 1e6 * cal.residuals[:, i], "o", ms=3, label=f"leg {i + 1}")
    else:  # target mode: each target's distance residual
        r = np.linalg.norm(cal.residuals.reshape(k.size, -1, 3), axis=-1)
        for t in range(r.shape[1]):
            ax.plot(k, 1e6 * r[:, t], "o", ms=3, label=f"target {t + 1}")
    ax.set_xlabel("pose")
    ax.set_ylabel("residual (um)")
    ax.set_title(f"calibration residuals, RMS {1e6 * cal.residual_rms:.3g} um")
    ax.legend(ncol=6, fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, Path(path))


def singular_values(path: str | Path, cal: Calibration) -> Path:
    """Singular values of the whitened Jacobian (log scale)."""
    plt = _figure()
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(np.arange(1, cal.singular_values.size + 1), cal.singular_values, "o-", ms=3)
    ax.set_xlabel("index")
    ax.set_ylabel("singular value (1/noise)" if cal.noise_known else "singular value")
    ax.set_title(f"identifiability: {len(cal.unidentifiable)} unidentifiable combination(s)")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return _save(fig, Path(path))


def vertex_error(path: str | Path, rep: dict[str, Any]) -> Path:
    """Vertex error (um) at the workspace corners before and after calibration."""
    plt = _figure()
    c = rep["corners"]
    fig, ax = plt.subplots(figsize=(9, 4))
    j = np.arange(1, len(c["label"]) + 1)
    ax.semilogy(j, 1e6 * np.asarray(c["before_m"]), "o", ms=3, label="before (nominal set)")
    ax.semilogy(j, 1e6 * np.asarray(c["after_m"]), "s", ms=3,
                label="after (predicted standard error)")
    ax.set_xlabel("workspace corner")
    ax.set_ylabel("vertex error (um)")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return _save(fig, Path(path))


def all_plots(folder: str | Path, rep: dict[str, Any], cal: Calibration) -> list[Path]:
    """The report's plots in ``folder``: residuals.png, singular_values.png and, with a
    workspace, vertex_error.png."""
    folder = Path(folder)
    files = [residuals(folder / "residuals.png", cal),
             singular_values(folder / "singular_values.png", cal)]
    if "corners" in rep:
        files.append(vertex_error(folder / "vertex_error.png", rep))
    return files
