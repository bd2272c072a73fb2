"""Figures written by the CLI (matplotlib, Agg canvas, no pyplot global state)."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _figure(width: float = 6.4, height: float = 4.8):
    from matplotlib.figure import Figure
    return Figure(figsize=(width, height), dpi=120, layout="constrained")


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    if path.parent != Path(""):
        path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)       # a bare Figure renders through the Agg canvas
    return path


def sparsity_plot(flat, path: str | Path) -> Path:
    """Spy plot of the Jacobian pattern with the blocks of dofs / states / algebraic marked."""
    from matplotlib.ticker import MaxNLocator

    n = flat.nx
    rowptr = np.asarray(flat.jac_rowptr, dtype=np.int64)
    rows = np.repeat(np.arange(n), np.diff(rowptr))
    cols = np.asarray(flat.jac_colind, dtype=np.int64)
    fig = _figure(6.0, 6.0)
    ax = fig.add_subplot()
    size = float(np.clip(300.0 / max(n, 1), 0.5, 12.0))     # about one cell of the 5-inch axes
    ax.plot(cols, rows, "s", markersize=size, color="tab:blue", markeredgewidth=0, linestyle="none")
    ax.set_xlim(-0.5, n - 0.5)
    ax.set_ylim(n - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("unknown")
    ax.set_ylabel("equation")
    blocks = [(label, start, stop) for label, start, stop in
              (("dofs q", 0, flat.nq), ("states z", flat.nq, flat.nq + flat.nz), ("algebraic w", flat.nq + flat.nz, n))
              if stop > start]
    for label, start, stop in blocks:
        if start > 0:
            ax.axvline(start - 0.5, color="0.35", linewidth=0.6)
            ax.axhline(start - 0.5, color="0.35", linewidth=0.6)
        if len(blocks) > 1:
            ax.text((start + stop - 1) / 2, -0.5 - 0.01 * n, label, ha="center", va="bottom", fontsize=8,
                    color="0.3", clip_on=False)
    ax.set_title(f"{flat.name}: Jacobian {n} x {n}, nnz {flat.jac_nnz}, density {flat.jac_density:.3g}",
                 fontsize=10, pad=16 if len(blocks) > 1 else 6)
    return _save(fig, path)


def chain_response_plot(t, x_selected: dict[str, np.ndarray], drift: np.ndarray, title: str,
                        path: str | Path) -> Path:
    """Displacements (mm) of a few masses and the relative total-energy drift versus time."""
    fig = _figure(7.0, 6.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for label, xs in x_selected.items():
        ax1.plot(t, 1e3 * xs, linewidth=0.8, label=label)
    ax1.set_ylabel("displacement (mm)")
    ax1.legend(loc="upper right", fontsize=8, ncols=len(x_selected))
    ax1.grid(True, linewidth=0.3)
    ax1.set_title(title, fontsize=10)
    ax2.plot(t, drift, linewidth=0.8, color="tab:red")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("(E - E0) / E0")
    ax2.grid(True, linewidth=0.3)
    ax2.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    return _save(fig, path)


def spectrum_plot(freq, amplitude, lines_hz, title: str, path: str | Path, note: str = "") -> Path:
    """Amplitude spectrum (log scale) with vertical lines at the analytic frequencies."""
    fig = _figure(7.5, 4.5)
    ax = fig.add_subplot()
    fmax = 1.15 * float(np.max(lines_hz))
    keep = freq <= fmax
    for i, f in enumerate(lines_hz):
        ax.axvline(f, color="tab:orange", linewidth=0.6, alpha=0.8, label="analytic" if i == 0 else None)
    ax.semilogy(freq[keep], amplitude[keep], linewidth=0.8, color="tab:blue", label="simulated")
    ax.set_xlim(0, fmax)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|X(f)| (m s)")
    ax.set_title(title + ("\n" + note if note else ""), fontsize=9)
    ax.grid(True, which="major", linewidth=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, path)
