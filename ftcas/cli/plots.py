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


def _real_shape(values: np.ndarray) -> np.ndarray:
    """Real part of a complex shape after turning its phase so that its largest entry is real."""
    values = np.asarray(values, dtype=complex)
    if not values.size:
        return values.real
    peak = values.flat[int(np.argmax(np.abs(values)))]
    return (values * np.exp(-1j * np.angle(peak))).real if peak != 0 else values.real


def _mode_panel(ax, mode, theta: np.ndarray, dof_names: list[str], belt_width: float, rim_ratio: float,
                spokes: int = 16):
    """One polar panel: the deformed belt (in plane) or a colour ring of the dominant displacement."""
    from matplotlib.collections import LineCollection

    col = {name: i for i, name in enumerate(dof_names)}
    D = np.asarray(mode.shape)
    ring = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(ring, np.ones_like(ring), linestyle="--", linewidth=0.7, color="0.55")
    closed = np.append(theta, theta[0] + 2 * np.pi)
    if mode.label.startswith("lateral bending"):
        k = mode.label.rsplit(" ", 1)[-1]
        name = f"a{k}"
        q, what = (D[:, col[name]], f"shape {name}") if name in col else (D[:, col["v"]], "lateral v")
    elif mode.plane == "out":
        q, what = (D[:, col["beta"]] * belt_width / 2, "twist β·b/2") if mode.label == "twist" else \
            (D[:, col["v"]], "lateral v")
    else:
        q = None
    if q is None:
        # in plane: r = (R + w) e_r + u e_t (R = 1), largest displacement drawn at a quarter of the radius
        uw = _real_shape(D[:, [col["u"], col["w"]]])
        amp = float(np.max(np.hypot(uw[:, 0], uw[:, 1])))
        s = 0.25 / amp if amp > 0 else 0.0
        u, w = s * uw[:, 0], s * uw[:, 1]
        angle, radius = theta + u, 1.0 + w        # linear: tangential u turns, radial w stretches
        ax.plot(np.append(angle, angle[0] + 2 * np.pi), np.append(radius, radius[0]), linewidth=1.4,
                color="tab:blue")
        # sidewall spokes from the rim (fixed) to every few belt nodes: rotation and shear show as tilt
        ax.plot(ring, np.full_like(ring, rim_ratio), linewidth=0.8, color="0.45")
        for i in np.linspace(0, theta.size, spokes, endpoint=False).astype(int):
            ax.plot([theta[i], angle[i]], [rim_ratio, radius[i]], linewidth=0.6, color="tab:orange")
            ax.plot([angle[i]], [radius[i]], "o", markersize=1.8, color="tab:orange")
    else:
        values = _real_shape(q)
        peak = float(np.max(np.abs(values)))
        values = values / peak if peak > 0 else values
        mid = 0.5 * (np.append(values, values[0])[:-1] + np.append(values, values[0])[1:])
        segs = np.stack([np.column_stack([closed[:-1], np.ones(theta.size)]),
                         np.column_stack([closed[1:], np.ones(theta.size)])], axis=1)
        lines = LineCollection(segs, cmap="RdBu_r", linewidths=5.0, capstyle="butt")
        lines.set_array(mid)
        lines.set_clim(-1.0, 1.0)
        ax.add_collection(lines)
        ax.text(0.5, 0.5, what, transform=ax.transAxes, ha="center", va="center", fontsize=7, color="0.3")
    ax.set_theta_direction(-1)      # e_r = (cos t, 0, -sin t): x to the right, z up
    ax.set_ylim(0.0, 1.32)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    ax.spines["polar"].set_visible(False)


def tire_modes_plot(modes, theta, dof_names: list[str], belt_width: float, title: str, path: str | Path,
                    rim_ratio: float = 0.6, count: int = 12, columns: int = 4, max_damping: float = 0.5) -> Path:
    """Grid of polar plots of the belt for the first ``count`` distinct mode shapes of ``tire_modes``.

    In-plane modes: the reference belt dashed and the deformed belt (radial w and tangential u, the
    largest displacement drawn at 25 % of the radius), the rim (``rim_ratio`` of the belt radius)
    and sidewall spokes from it to 16 belt nodes, which show tangential motion. Out-of-plane and
    lateral-bending modes: a colour ring of the lateral displacement v (the edge displacement
    beta b/2 for twist, the shape coefficient a_k for lateral bending k), red positive, blue
    negative. Shapes are the real part after turning the phase so the largest entry
    is real; on a spinning rim a forward/backward pair sharing one shape gets one panel. Modes
    damped more than ``max_damping`` (relaxation of the Maxwell and friction states, which turn
    slightly oscillatory on a spinning rim) are left out.
    """
    theta = np.asarray(theta, dtype=float)
    panels = []          # (mode, fixed frequencies seen from the axle)
    overdamped = 0
    for mode in modes:
        if mode.damping_ratio > max_damping:
            overdamped += 1
            continue
        if panels and mode.shape is panels[-1][0].shape:
            panels[-1][1].append(mode.frequency_fixed_hz)
            continue
        if len(panels) == count:
            break
        panels.append((mode, [mode.frequency_fixed_hz]))
    if not panels:
        raise ValueError(f"no modes to plot (all {overdamped} damped more than {max_damping:g})")
    rows = -(-len(panels) // columns)
    cols = min(columns, len(panels))
    fig = _figure(2.45 * cols, 2.6 * rows + 0.7)
    for i, (mode, fixed) in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1, projection="polar")
        _mode_panel(ax, mode, theta, dof_names, belt_width, float(np.clip(rim_ratio, 0.3, 0.8)))
        extra = [f"x{mode.multiplicity}"] if mode.multiplicity > 1 else []
        if mode.direction != "standing" or any(abs(f - mode.frequency_hz) > 1e-9 for f in fixed):
            extra.append("axle " + " / ".join(f"{f:.1f}" for f in fixed) + " Hz")
        if mode.direction != "standing" and len(fixed) == 1:
            extra.append(mode.direction)
        ax.set_title(f"f = {mode.frequency_hz:.1f} Hz, {mode.plane} n={mode.n} {mode.label}"
                     + ("\n" + ", ".join(extra) if extra else ""), fontsize=7.5)
    fig.suptitle(title, fontsize=10)
    fig.supxlabel("in plane: belt at rest dashed, deformed belt blue (w, u scaled), rim grey with spokes to 16 nodes; "
                  "out of plane / lateral bending: displacement as colour (red +, blue -)"
                  + (f"\n{overdamped} overdamped mode(s) (damping ratio > {max_damping:g}) not drawn" if overdamped
                     else ""), fontsize=7.5,
                  color="0.3")
    return _save(fig, path)



def curve_plot(x, y, xlabel: str, ylabel: str, title: str, path: str | Path, markers: bool = True,
               from_zero: tuple[bool, bool] = (True, True), zero_line: bool = False, labels=None):
    """One measured curve as a rig reports it: points joined, axes from zero, grid; optional point labels."""
    fig = _figure(6.0, 4.5)
    ax = fig.add_subplot()
    ax.plot(x, y, "-o" if markers else "-", color="tab:blue", markersize=4, linewidth=1.2)
    for xi, yi, text in zip(x, y, labels or []):
        if text:
            ax.annotate(text, (xi, yi), textcoords="offset points", xytext=(6, -10), fontsize=8, color="0.3")
    if zero_line:
        ax.axhline(0, color="0.5", linewidth=0.6)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if from_zero[0]:
        ax.set_xlim(left=0)
    if from_zero[1]:
        ax.set_ylim(bottom=0)
    ax.grid(True, linewidth=0.3)
    ax.set_title(title, fontsize=10)
    return _save(fig, path)


def controller_plot(t, runs: dict, path: str | Path, title: str) -> Path:
    """Body acceleration, dynamic tire load and suspension travel of several controllers over one run."""
    fig = _figure(7.5, 7.5)
    axes = fig.subplots(3, 1, sharex=True)
    panels = (("body_acceleration", 1.0, "body acceleration (m/s²)"), ("tire_load", 1e-3, "tire load (kN)"),
              ("suspension_travel", 1e3, "suspension travel (mm)"))
    styles = {"passive": ("0.45", "-"), "optimal (replay)": ("tab:red", "-"), "mpc": ("tab:blue", "-"),
              "skyhook": ("tab:green", "--"), "groundhook": ("tab:purple", "--"), "passive_tuned": ("tab:orange", ":")}
    for ax, (name, scale, label) in zip(axes, panels):
        for key, run in runs.items():
            color, line = styles.get(key, ("k", "-"))
            ax.plot(t, np.asarray(run.outputs[name]) * scale, line, color=color, linewidth=1.1, label=key)
        ax.set_ylabel(label)
        ax.grid(True, linewidth=0.3)
    axes[0].legend(fontsize=8, ncol=3, loc="upper right")
    axes[-1].set_xlabel("time in the window (s)")
    axes[0].set_title(title, fontsize=10)
    return _save(fig, path)
