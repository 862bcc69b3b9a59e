"""Fig. 7: failure pattern of the compact of case 1 in unconfined compression.

One panel per snapshot taken at a prescribed strain (the paper's 1.1, 2.51, 4.56 and 6.13 %; those
the run holds; a panel taken at one of the published stages, studies/published.py, carries its
letter A-D in its corner, and a note above the panels says so): the particles whose centre lies in
the vertical slab |y| < SLAB_DIAMETERS mean particle diameters, drawn as circles of their radius
projected onto the x-z plane (the slab seen from -y: particles nearer the viewer drawn on top),
coloured by their horizontal speed v_h = sqrt(vx^2 + vy^2). The colour scale is logarithmic and
shared by all panels: from SPEED_DECADES decades below the largest drawn speed up to it (slower
particles take the lowest colour). Log, because the speeds of the failing compact span orders of
magnitude: a shear band or a spalling side moves at about the punch speed while the intact core
barely moves, and a linear scale would show only the fastest few particles. The colour bar is under
the panels. The grey lines are the punch faces. The view spans VIEW_RADII die radii either side of
the axis; particles of the slab outside it (thrown off the compact) are counted in the table
(n_outside_view), not shown.

Table (CSV), one row per panel: snapshot, published_stage (A-D, empty if none), strain,
n_shown (slab particles), n_outside_view,
median_vh_m_s, max_vh_m_s, slab_half_width_m, punch_velocity_m_s, color_min_m_s,
color_max_m_s.

Snakemake script (rule fig07), or:
    /usr/bin/python3 figures/fig07_failure.py OUT.pdf RUN_OF_CASE1.h5
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.collections import EllipseCollection
from matplotlib.colors import LogNorm

import style  # noqa: I100 (sets the Agg backend before pyplot is imported anywhere)
from bonds import COMPRESS, horizontal_speed, read_snapshot, stage_letters, strain_snapshots
from runs import single_run_script

import matplotlib.pyplot as plt  # noqa: E402,I100

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "studies"))
import published  # noqa: E402 (the paper's values and their source)

PUBLISHED_NOTE = published.FAILURE_STAGES_NOTE

SLAB_DIAMETERS = 1.0  # half-thickness of the drawn slab, in mean particle diameters
SPEED_DECADES = 3.0  # colour range below the largest drawn speed
VIEW_RADII = 1.6  # half-width of the view, in die radii
MAX_PANELS = 4
SPEED_CMAP = "viridis"


def slab(snap):
    """Rows of the snapshot drawn in its panel, back (large y) to front (small y): index array
    into the snapshot's arrays; and the slab half-width [m]."""
    half = SLAB_DIAMETERS * 2.0 * float(np.mean(snap["radius"]))
    y = snap["position"][:, 1]
    rows = np.flatnonzero(np.abs(y) < half)
    return rows[np.argsort(-y[rows], kind="stable")], half


def panels(run):
    """[(label, strain, snapshot)] of the strain snapshots of the compression, at most
    MAX_PANELS."""
    found = []
    for label, strain in strain_snapshots(run, COMPRESS)[:MAX_PANELS]:
        snap = read_snapshot(run.path, label)
        if snap is not None:
            found.append((label, strain, snap))
    return found


def build_figure(run):
    """run: the Run of case 1; returns (figure, table of the panels). Each panel's particles are
    one EllipseCollection (gid "particles") whose colour array is v_h [m/s] of the drawn rows."""
    die_radius = 0.5 * float(run.attrs["die_diameter"])
    punch_velocity = float(run.stage_attrs(COMPRESS).get("punch_velocity", np.nan))
    found = panels(run)
    letters = stage_letters([(label, strain) for label, strain, _ in found],
                            published.FAILURE_STAGES)
    drawn = []
    for label, strain, snap in found:
        rows, half = slab(snap)
        drawn.append((label, strain, snap, rows, half, horizontal_speed(snap["velocity"][rows])))
    top = max((float(np.max(vh)) for *_, vh in drawn if vh.size), default=0.0)
    vmax = top if top > 0 else 1.0
    norm = LogNorm(vmin=vmax * 10.0 ** -SPEED_DECADES, vmax=vmax)
    cmap = plt.get_cmap(SPEED_CMAP).copy()
    cmap.set_bad(cmap(0.0))  # a particle at rest (v_h = 0, no logarithm) as the slowest colour

    n = max(1, len(drawn))
    view = VIEW_RADII * die_radius * 1e3
    z_max = max((float(s["attrs"].get("top_z", np.max(s["position"][:, 2]))) for _, _, s, *_ in drawn),
                default=2.0 * die_radius) * 1e3
    # Figure height from the panels' equal-aspect boxes, plus room for titles and labels.
    panel_width = 0.88 * style.DOUBLE_COLUMN / n
    height = min(1.6 * style.DOUBLE_COLUMN, panel_width * 1.11 * z_max / (2.0 * view) + 1.25)
    fig = plt.figure(figsize=(style.DOUBLE_COLUMN, height))
    grid = fig.add_gridspec(1, n, wspace=0.12, left=0.08, right=0.98, bottom=1.05 / height,
                            top=1.0 - 0.25 / height)
    rows_out, particles, axes = [], None, []
    for k, (label, strain, snap, rows, half, vh) in enumerate(drawn):
        ax = fig.add_subplot(grid[0, k])
        axes.append(ax)
        xz = snap["position"][rows][:, [0, 2]] * 1e3
        d = 2.0 * snap["radius"][rows] * 1e3
        particles = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=xz,
                                      offset_transform=ax.transData, cmap=cmap, norm=norm,
                                      edgecolors="k", linewidths=0.15)
        particles.set_array(vh)
        particles.set_gid("particles")
        ax.add_collection(particles)
        bottom = float(snap["attrs"].get("bottom_z", 0.0)) * 1e3
        top_z = float(snap["attrs"].get("top_z", np.nan)) * 1e3
        for z in (bottom, top_z):
            if np.isfinite(z):
                ax.plot([-view, view], [z, z], color="0.45", lw=1.0)
        ax.set_xlim(-view, view)
        ax.set_ylim(bottom - 0.05 * z_max, 1.06 * z_max)
        ax.set_aspect("equal")
        ax.set_title(f"$\\varepsilon$ = {100.0 * strain:.2f} %")
        if label in letters:
            ax.text(0.04, 0.97, letters[label], transform=ax.transAxes, fontweight="bold",
                    va="top", ha="left", gid="published_stage")
        ax.set_xlabel("x [mm]")
        if k == 0:
            ax.set_ylabel("height z [mm]")
        else:
            ax.tick_params(labelleft=False)
        outside = int(np.sum(np.abs(xz[:, 0]) - 0.5 * d > view))
        rows_out.append({
            "snapshot": label,
            "published_stage": letters.get(label, ""),
            "strain": strain,
            "n_shown": int(rows.size),
            "n_outside_view": outside,
            "median_vh_m_s": float(np.median(vh)) if vh.size else np.nan,
            "max_vh_m_s": float(np.max(vh)) if vh.size else np.nan,
            "slab_half_width_m": half,
            "punch_velocity_m_s": punch_velocity,
            "color_min_m_s": norm.vmin,
            "color_max_m_s": norm.vmax,
        })
    if letters:
        fig.text(0.5, 1.0, PUBLISHED_NOTE, ha="center", va="bottom", fontsize=7,
                 gid="published_note")
    if particles is not None:
        # Horizontal colour bar under the panels, as wide as their (equal-aspect) boxes.
        for a in (axes[0], axes[-1]):
            a.apply_aspect()
        x0, x1 = axes[0].get_position().x0, axes[-1].get_position().x1
        y0 = axes[0].get_position().y0 - 0.47 / height  # below the x labels
        cax = fig.add_axes([x0 + 0.2 * (x1 - x0), y0, 0.6 * (x1 - x0), 0.08 / height])
        fig.colorbar(particles, cax=cax, orientation="horizontal", extend="min",
                     label="horizontal speed $v_h = \\sqrt{v_x^2 + v_y^2}$ [m/s]")
    else:
        ax = fig.add_subplot(grid[0, 0])
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no strain snapshots of the compression", ha="center", va="center",
                transform=ax.transAxes)
    cols = ["snapshot", "published_stage", "strain", "n_shown", "n_outside_view", "median_vh_m_s",
            "max_vh_m_s", "slab_half_width_m", "punch_velocity_m_s", "color_min_m_s", "color_max_m_s"]
    return fig, pd.DataFrame(rows_out, columns=cols)


if "snakemake" in globals():
    single_run_script(build_figure, __doc__, sm=snakemake)  # noqa: F821 (injected by Snakemake)
elif __name__ == "__main__":
    single_run_script(build_figure, __doc__, argv=sys.argv[1:])
