"""The report's figures (PNG beside the report): drum yaw and tilt, γ per cable, γ error
against dL0, the tracking error along the path, the structure's height map, the FK times.
A figure without data is left out; one that cannot be drawn is named in the report with why,
and the others are still drawn."""
import os

import numpy as np

from .height_map import HEIGHT_CELL_M


def _time_axis(t_s):
    """(x values, label, seconds per unit)."""
    if t_s.size and t_s[-1] > 7200:
        return t_s / 3600.0, "run time (h, breaks between bags removed)", 3600.0
    return t_s / 60.0, "run time (min, breaks between bags removed)", 60.0


def _break_lines(ax, a, scale):
    for run_t in a.clock.breaks:
        ax.axvline(run_t / scale, color="0.6", lw=0.8, ls=":")


def _curve_xy(a, count=3000):
    _, curve = a.curve.sample(count)
    return np.r_[curve[:, 0], curve[:1, 0]], np.r_[curve[:, 1], curve[:1, 1]]


def yaw_tilt(plt, a):
    s = a.sensors
    t, mean, lo, hi = s.yaw_tilt.arrays() if a.truth else s.yaw_tilt_estimate.arrays()
    te, me, _, _ = s.yaw_tilt_estimate.arrays() if a.truth else (np.zeros(0),) * 4
    if not t.size:
        return None
    x, label, scale = _time_axis(t)
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("yaw (deg)", "tilt (deg)"))):
        ax.fill_between(x, np.degrees(lo[:, k]), np.degrees(hi[:, k]), color="C0", alpha=0.3, lw=0)
        ax.plot(x, np.degrees(mean[:, k]), color="C0", lw=0.8,
                label="truth" if a.truth else ("estimate (state yaw)" if k == 0 else "estimate (IMU)"))
        if te.size:
            ax.plot(te / scale, np.degrees(me[:, k]), color="C1", lw=0.6,
                    label="estimate (state yaw)" if k == 0 else "estimate (IMU)")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        _break_lines(ax, a, scale)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(label)
    return fig, "Drum yaw and tilt against time (%s; band: min-max of each bin)" % (
        "truth, estimate overlaid" if a.truth else "estimate")


def gamma_per_cable(plt, a):
    t, mean, _, _ = a.sensors.gamma.arrays()
    if not t.size:
        return None
    x, label, scale = _time_axis(t)
    fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(x, np.degrees(mean[:, i]), lw=0.8, label="γ_t (model, taut)")
        ax.plot(x, np.degrees(mean[:, 4 + i]), lw=0.8, label="γ_m (accelerometer)")
        ax.set_ylabel("cable %d (deg)" % i)
        ax.grid(alpha=0.3)
        _break_lines(ax, a, scale)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(label)
    return fig, "γ_t and γ_m against time per cable (slack detector, /cdpr/slack)"


def gamma_error_vs_dl0(plt, a):
    if not a.sensors.gamma_vs_dl0:
        return None
    g = np.asarray(a.sensors.gamma_vs_dl0)
    fig, ax = plt.subplots(figsize=(7, 5))
    for i in range(4):
        sel = g[:, 0] == i
        if np.any(sel):
            ax.scatter(1e3 * g[sel, 1], np.degrees(g[sel, 2]), s=4, label="cable %d" % i)
    # A few samples far out (the IK's other branch at a stop) would squash the plot.
    lo, hi = np.percentile(1e3 * g[:, 1], [0.5, 99.5])
    pad = 0.1 * max(hi - lo, 1.0)
    outside = int(np.sum((1e3 * g[:, 1] < lo - pad) | (1e3 * g[:, 1] > hi + pad)))
    ax.set_xlim(lo - pad, hi + pad)
    if outside:
        ax.text(0.98, 0.02, "%d of %d samples outside the axis" % (outside, len(g)),
                transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
    ax.set_xlabel("dL0: extra unstrained length (mm)")
    ax.set_ylabel("γ_t − γ_m (deg)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return fig, "γ_t − γ_m against dL0; dL0 from %s" % a.sensors.dl0_source


def tracking_error_map(plt, a):
    t, mean, _, _ = a.track_points.arrays()
    if not t.size:
        return None
    fig, ax = plt.subplots(figsize=(8, 7))
    ax.plot(*_curve_xy(a), color="0.7", lw=3, zorder=1, label="trajectory")
    err = 1e3 * mean[:, 2]
    lim = max(1e-3, float(np.max(np.abs(err))))
    sc = ax.scatter(mean[:, 0], mean[:, 1], c=err, cmap="coolwarm", vmin=-lim, vmax=lim, s=4, zorder=2)
    if a.worst:
        ax.plot(a.worst[2], a.worst[3], "kx", ms=10, label="max |error|")
    fig.colorbar(sc, ax=ax, label="distance B-curve (mm, + left of travel)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=8)
    return fig, "Tracking error along the path while printing, B from %s" % a.source


def structure_height_map(plt, a):
    cells, source = a.sensors.height_map()
    if not cells:
        return None
    ij = np.array(list(cells.keys()))
    z = np.array(list(cells.values()))
    i0, j0 = ij.min(axis=0)
    grid = np.full(tuple(ij.max(axis=0) - ij.min(axis=0) + 1), np.nan)
    grid[ij[:, 0] - i0, ij[:, 1] - j0] = z
    fig, ax = plt.subplots(figsize=(8, 7))
    extent = [i0 * HEIGHT_CELL_M, (i0 + grid.shape[0]) * HEIGHT_CELL_M,
              j0 * HEIGHT_CELL_M, (j0 + grid.shape[1]) * HEIGHT_CELL_M]
    ax.set_facecolor("0.85")  # cells without a point
    im = ax.imshow(1e3 * grid.T, origin="lower", extent=extent, cmap="viridis")
    ax.plot(*_curve_xy(a), color="k", lw=0.6, alpha=0.6, label="trajectory")
    ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(im, ax=ax, label="height (mm)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return fig, ("Structure height map: median height per %.0f cm cell, the highest over the layers,"
                 " from %s" % (100 * HEIGHT_CELL_M, source))


def fk_time(plt, a):
    s = a.sensors
    fk = s.fk if s.fk.stat.n else s.fk_diag
    fk.flush()
    counts = fk.counts[1:-1]  # without the under- and overflow bins
    nz = np.nonzero(counts)[0]
    if not nz.size:
        return None
    lo_k, hi_k = nz[0], nz[-1] + 1
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.stairs(counts[lo_k:hi_k], fk.edges[lo_k:hi_k + 1], fill=True)
    ax.set_xscale("log")
    ax.set_xlabel("FK time (µs)")
    ax.set_ylabel("states")
    ax.grid(alpha=0.3)
    return fig, "FK time distribution (%s)" % ("/cdpr/state fk_time_us" if s.fk.stat.n else
                                               "kinematics diagnostics")


FIGURES = (("drum_yaw_tilt.png", yaw_tilt), ("gamma_per_cable.png", gamma_per_cable),
           ("gamma_error_vs_dl0.png", gamma_error_vs_dl0),
           ("tracking_error_map.png", tracking_error_map),
           ("structure_height_map.png", structure_height_map), ("fk_time.png", fk_time))


def make_figures(a, out_dir):
    """([(file name, caption)] drawn, [(file name, why)] that could not be)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    drawn, failed = [], []
    for name, draw in FIGURES:
        try:
            made = draw(plt, a)
            if made is None:
                continue
            fig, caption = made
            fig.tight_layout()
            fig.savefig(os.path.join(out_dir, name), dpi=100)
            drawn.append((name, caption))
        except Exception as error:  # noqa: BLE001 - one figure lost, never the report
            failed.append((name, "%s: %s" % (type(error).__name__, error)))
        finally:
            plt.close("all")
    return drawn, failed
