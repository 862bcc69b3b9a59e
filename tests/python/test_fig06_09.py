"""Figs. 6-9 (unconfined compression, failure pattern, broken bonds, bond angles) on real solver
output of the tiny bonded scene. Expected numbers are read from the run file with h5py here, not
through the figure scripts' own readers."""
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import EllipseCollection
from matplotlib.colors import LogNorm
from matplotlib.container import BarContainer

from conftest import REPO, TINY_BONDED_STRAINS, TINY_TARGET, tool_env

import fig06_strength  # noqa: E402 (conftest puts figures/ on sys.path)
import fig07_failure  # noqa: E402
import fig08_broken_bonds  # noqa: E402
import fig09_bond_angles  # noqa: E402
from runs import Run

FIGURES = REPO / "figures"
SCRIPTS = ["fig06_strength", "fig07_failure", "fig08_broken_bonds", "fig09_bond_angles"]


def _labels(strains):
    return [f"compress_strain_{s:.4f}" for s in strains]


@pytest.fixture(scope="module")
def raw(tiny_bonded_run):
    """What the figures must show, straight from the file."""
    with h5py.File(tiny_bonded_run, "r") as f:
        comp = f["timeseries/compress"]
        br = f["bonds/breaks"]
        snaps = {}
        for label in _labels(TINY_BONDED_STRAINS):
            s = f[f"snapshots/{label}"]
            snaps[label] = {
                "strain": float(s.attrs["strain"]),
                "position": s["position"][()],
                "radius": s["radius"][()],
                "velocity": s["velocity"][()],
                "broken_bonds": s["broken_bonds"][()],
                "intact": len(f[f"bonds/{label}/i"]),
            }
        # The study's stress: over the compact's section at the start of the compression, D/2
        # times the radial spring-back (90th percentile of the centres' distance from the axis,
        # at bond_end over compact_end); the solver's column and attribute are over the die area.
        def q90(snap):
            x = f[f"snapshots/{snap}/position"][()]
            return float(np.quantile(np.hypot(x[:, 0], x[:, 1]), 0.9))

        spring_back = q90("bond_end") / q90("compact_end")
        ratio = 1.0 / spring_back**2
        return {
            "strain": comp["strain"][()],
            "stress": comp["stress"][()] * ratio,
            "strength": float(comp.attrs["strength"]) * ratio,
            "area_ratio": ratio,
            "compact_radius": 0.5 * float(f.attrs["die_diameter"]) * spring_back,
            "compact_reach": float(comp.attrs["compact_radius"]),
            "strain_at_peak": float(comp.attrs["strain_at_peak"]),
            "compress_attrs": dict(comp.attrs),
            "consolidation": float(f["timeseries/compact/pressure_top"][-1]),
            "created": int(f["bonds"].attrs["created"]),
            "break_strain": br["strain"][()],
            "break_mode": br["mode"][()],
            "break_angle": br["angle_deg"][()],
            "snaps": snaps,
        }


@pytest.fixture(scope="module", params=SCRIPTS)
def made(request, tiny_bonded_run, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / f"{request.param}.pdf"
    proc = subprocess.run(
        [sys.executable, str(FIGURES / f"{request.param}.py"), str(out), str(tiny_bonded_run)],
        capture_output=True,
        text=True,
        timeout=300,
        env=tool_env(),
    )
    assert proc.returncode == 0, proc.stderr
    return out


def test_writes_pdf_png_and_csv(made):
    assert made.read_bytes()[:5] == b"%PDF-"
    assert made.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(pd.read_csv(made.with_suffix(".csv"))) > 0


def test_fig06_curve_and_strength(tiny_bonded_run, raw):
    fig, table = fig06_strength.build_figure([Run(tiny_bonded_run, case="1")])
    axa, axb = fig.axes
    assert axa.get_xlabel() == "axial strain [%]" and axa.get_ylabel() == "axial stress [MPa]"
    assert "consolidation pressure [MPa]" == axb.get_xlabel()
    assert "strength [MPa]" in axb.get_ylabel()

    (curve,) = [line for line in axa.get_lines() if line.get_gid() != "published"]
    np.testing.assert_allclose(curve.get_xdata(), 100.0 * raw["strain"], rtol=1e-12, atol=0)
    np.testing.assert_allclose(curve.get_ydata(), raw["stress"] / 1e6, rtol=1e-12, atol=0)
    assert f"{TINY_TARGET:.3f}" in axa.get_legend().get_texts()[0].get_text()

    (point,) = axb.get_lines()  # one case: one point, no trend line
    (x,), (y,) = point.get_xdata(), point.get_ydata()
    assert y == pytest.approx(raw["strength"] / 1e6, rel=1e-12)
    assert x == pytest.approx(raw["consolidation"] / 1e6, rel=1e-12)
    assert [t.get_text() for t in axb.texts if t.get_text()[0].isdigit()] == [f"{TINY_TARGET:.3f}"]
    # The solver's strength is the peak over every step; the stored curve is sampled, so its
    # maximum cannot exceed it, and on this run comes within a few per cent of it.
    assert raw["stress"].max() <= raw["strength"] < 1.05 * raw["stress"].max()
    assert raw["strain"][0] <= raw["strain_at_peak"] <= raw["strain"][-1]
    (peak,) = axa.collections
    np.testing.assert_allclose(peak.get_offsets()[0],
                               [100 * raw["strain_at_peak"], raw["strength"] / 1e6], rtol=1e-12)

    summary = table[table["panel"] == "b"]
    assert len(summary) == 1
    row = summary.iloc[0]
    assert row["target_packing"] == pytest.approx(TINY_TARGET)
    assert row["strength_mpa"] == pytest.approx(raw["strength"] / 1e6, rel=1e-12)
    assert row["strain_at_peak"] == pytest.approx(raw["strain_at_peak"], rel=1e-12)
    assert row["curve_max_mpa"] == pytest.approx(raw["stress"].max() / 1e6, rel=1e-12)
    assert (table["panel"] == "a").sum() == raw["strain"].size


def test_fig06_one_line_and_point_per_case(tiny_bonded_run):
    runs = [Run(tiny_bonded_run, case="1"), Run(tiny_bonded_run, case="2")]
    fig, table = fig06_strength.build_figure(runs)
    axa, axb = fig.axes
    lines = [line for line in axa.get_lines() if line.get_gid() != "published"]
    assert [line.get_gid() for line in lines] == ["case1", "case2"]
    assert len({line.get_color() for line in lines}) == 2
    points = [line for line in axb.get_lines() if line.get_gid() in ("case1", "case2")]
    assert len(points) == 2 and all(len(p.get_xdata()) == 1 for p in points)
    assert list(table.loc[table["panel"] == "b", "case"]) == ["1", "2"]


def test_stress_is_over_the_compacts_section(tiny_bonded_run, raw):
    """The study's stress is over the compact's section, D/2 times its radial spring-back
    measured on the 90th percentile of the centres' distance from the axis: the solver's
    stress times the area ratio; the strength table has both. (The tiny compact has no liquid
    bridges: particles roll off its side when the die is removed and reach far beyond it, which
    must not set the section.)"""
    with h5py.File(tiny_bonded_run, "r") as f:
        die_d = float(f.attrs["die_diameter"])
        solver_strength = float(f["timeseries/compress"].attrs["strength"])
    assert raw["area_ratio"] == pytest.approx((0.5 * die_d / raw["compact_radius"]) ** 2,
                                              rel=1e-9)
    assert 0.5 < raw["area_ratio"] < 1.25  # no bridges: the bulk spreads (~0.73 here)
    assert raw["compact_reach"] > raw["compact_radius"]  # the outermost particle, not the section
    sys.path.insert(0, str(REPO / "studies"))
    import summarise_strength  # noqa: PLC0415

    row = summarise_strength.summarise(Run(tiny_bonded_run, case="1"))
    assert row["strength_pa"] == pytest.approx(raw["strength"], rel=1e-12)
    assert row["strength_die_area_pa"] == pytest.approx(solver_strength, rel=1e-12)
    assert row["area_ratio"] == pytest.approx(raw["area_ratio"], rel=1e-12)
    assert row["compact_radius_m"] == pytest.approx(raw["compact_radius"], rel=1e-12)
    assert row["compact_reach_m"] == pytest.approx(raw["compact_reach"], rel=1e-12)


def test_stress_of_a_run_without_the_compacts_section_is_refused(tiny_bonded_run, tmp_path):
    bonds = __import__("bonds")
    dst = tmp_path / "run.h5"
    shutil.copy(tiny_bonded_run, dst)
    with h5py.File(dst, "r+") as f:
        del f["snapshots/bond_end"]
    with pytest.raises(ValueError, match="no snapshot 'bond_end'"):
        bonds.strength(Run(dst, case="1"))


def test_published_marks(tiny_bonded_run):
    """Fig. 6a marks the published peak strain (~4 %), Figs. 7-8 the published stages A-D
    (the tiny run holds the first three)."""
    fig, _ = fig06_strength.build_figure([Run(tiny_bonded_run, case="1")])
    (mark,) = [line for line in fig.axes[0].get_lines() if line.get_gid() == "published"]
    assert list(mark.get_xdata()) == [4.0, 4.0]
    assert any("He et al. (2015)" in t.get_text() for t in fig.axes[0].texts)
    fig, table = fig07_failure.build_figure(Run(tiny_bonded_run, case="1"))
    assert list(table["published_stage"]) == ["A", "B", "C"]
    assert sorted(t.get_text() for ax in fig.axes for t in ax.texts
                  if t.get_gid() == "published_stage") == ["A", "B", "C"]
    assert any("He et al. (2015)" in t.get_text() for t in fig.texts)
    fig, table = fig08_broken_bonds.build_figure(Run(tiny_bonded_run, case="1"))
    assert list(table["published_stage"]) == ["A", "B", "C"]
    assert [t.get_text() for t in fig.axes[0].texts if t.get_gid() == "published_stage"] == [
        "A", "B", "C"]


def test_fig07_colours_are_horizontal_speeds(tiny_bonded_run, raw):
    fig, table = fig07_failure.build_figure(Run(tiny_bonded_run, case="1"))
    panels = [ax for ax in fig.axes if any(c.get_gid() == "particles" for c in ax.collections)]
    assert len(panels) == len(TINY_BONDED_STRAINS)
    assert [ax.get_title() for ax in panels] == [
        f"$\\varepsilon$ = {100 * raw['snaps'][label]['strain']:.2f} %"
        for label in _labels(TINY_BONDED_STRAINS)]
    assert list(table["snapshot"]) == _labels(TINY_BONDED_STRAINS)
    norms = []
    for ax, label, (_, row) in zip(panels, _labels(TINY_BONDED_STRAINS), table.iterrows()):
        snap = raw["snaps"][label]
        (coll,) = [c for c in ax.collections if isinstance(c, EllipseCollection)]
        half = fig07_failure.SLAB_DIAMETERS * 2.0 * snap["radius"].mean()
        keep = np.abs(snap["position"][:, 1]) < half
        vh = np.hypot(snap["velocity"][keep, 0], snap["velocity"][keep, 1])
        drawn = np.asarray(coll.get_array())
        assert 0 < drawn.size < len(snap["radius"])  # a slab, not the whole compact
        # the same particles (matched by their x-z centre), with their own horizontal speed
        expected = {tuple(np.round(p, 9)): v for p, v in
                    zip(snap["position"][keep][:, [0, 2]] * 1e3, vh)}
        got = {tuple(np.round(p, 9)): v for p, v in zip(coll.get_offsets(), drawn)}
        assert got.keys() == expected.keys()
        for key, v in got.items():
            assert v == pytest.approx(expected[key], rel=1e-12, abs=0)
        assert row["n_shown"] == drawn.size
        assert row["median_vh_m_s"] == pytest.approx(np.median(vh))
        assert row["max_vh_m_s"] == pytest.approx(vh.max())
        norms.append(coll.norm)
    # one shared logarithmic scale, up to the fastest drawn particle
    assert all(n is norms[0] for n in norms) and isinstance(norms[0], LogNorm)
    assert norms[0].vmax == pytest.approx(table["max_vh_m_s"].max())
    (cbar,) = [ax for ax in fig.axes if "m/s" in ax.get_xlabel()]
    assert "horizontal speed" in cbar.get_xlabel()


def test_fig08_counts_follow_the_break_log(tiny_bonded_run, raw):
    fig, table = fig08_broken_bonds.build_figure(Run(tiny_bonded_run, case="1"))
    ax = fig.axes[0]
    bars = {c.get_label(): [p.get_height() for p in c] for c in ax.containers
            if isinstance(c, BarContainer)}
    assert set(bars) == {"tension", "shear", "total"}
    assert "strain [%]" in ax.get_xlabel() and "broken bonds" in ax.get_ylabel()
    assert [t.get_text() for t in ax.get_xticklabels()] == [
        f"{100 * raw['snaps'][label]['strain']:.2f}" for label in _labels(TINY_BONDED_STRAINS)]
    created = raw["created"]
    assert created > 0 and list(table["bonds_created"]) == [created] * len(table)
    for k, label in enumerate(_labels(TINY_BONDED_STRAINS)):
        snap = raw["snaps"][label]
        upto = raw["break_strain"] <= snap["strain"]
        tension = int(np.sum(upto & (raw["break_mode"] == 1)))
        shear = int(np.sum(upto & (raw["break_mode"] == 2)))
        assert (bars["tension"][k], bars["shear"][k], bars["total"][k]) == (tension, shear,
                                                                           tension + shear)
        row = table.iloc[k]
        assert row["fraction_tension"] == pytest.approx(tension / created, rel=1e-12)
        assert row["fraction_shear"] == pytest.approx(shear / created, rel=1e-12)
        assert row["fraction_total"] == pytest.approx((tension + shear) / created, rel=1e-12)
        # The solver's other records of the same breaks: per-particle counts (two per break)
        # and the bonds still intact at the snapshot.
        assert snap["broken_bonds"].sum() == 2 * (tension + shear), label
        assert snap["intact"] == created - (tension + shear), label
    (sec,) = ax.child_axes  # the right axis: the same bars as a percentage of `created`
    assert "%" in sec.get_ylabel()
    fig.canvas.draw()
    np.testing.assert_allclose(sec.get_ylim(), 100.0 * np.array(ax.get_ylim()) / created)


def test_fig09_histogram_at_the_peak(tiny_bonded_run, raw):
    fig, table = fig09_bond_angles.build_figure(Run(tiny_bonded_run, case="1"))
    ax = fig.axes[0]
    assert "deg" in ax.get_xlabel() and "broken bonds" in ax.get_ylabel()
    assert table["theta_lo_deg"].iloc[0] == 0 and table["theta_hi_deg"].iloc[-1] == 90
    assert np.allclose(np.diff(table["theta_lo_deg"]), fig09_bond_angles.BIN_DEG)
    assert np.array_equal(table["total"], table["tension"] + table["shear"])

    upto = raw["break_strain"] <= raw["strain_at_peak"]
    assert upto.any(), "the tiny run breaks its first bonds before the peak"
    assert set(table["basis"]) == {"peak"}
    assert table["total"].sum() == upto.sum() == table["n_breaks"].iloc[0]
    for mode, name in ((1, "tension"), (2, "shear")):
        expected, _ = np.histogram(raw["break_angle"][upto & (raw["break_mode"] == mode)],
                                   bins=np.arange(0, 91, 10))
        assert np.array_equal(table[name], expected), name
    bars = {c.get_label(): [p.get_height() for p in c] for c in ax.containers
            if isinstance(c, BarContainer)}
    assert bars == {"tension": list(table["tension"]), "shear": list(table["shear"])}
    assert "peak" in ax.get_title() and f"{100 * raw['strain_at_peak']:.2f}" in ax.get_title()


def _edited_copy(src, dst, no_breaks=False, strain_at_peak=None):
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        if strain_at_peak is not None:
            f["timeseries/compress"].attrs["strain_at_peak"] = strain_at_peak
        if no_breaks:
            g = f["bonds/breaks"]
            for name in list(g):
                dtype = g[name].dtype
                del g[name]
                g.create_dataset(name, shape=(0,), dtype=dtype)
    return dst


def test_none_broken_by_the_peak_counts_all_breaks(tiny_bonded_run, raw, tmp_path):
    early = 0.5 * raw["break_strain"].min()  # a peak before the first break
    run = Run(_edited_copy(tiny_bonded_run, tmp_path / "run.h5", strain_at_peak=early), case="1")
    fig, table = fig09_bond_angles.build_figure(run)
    assert set(table["basis"]) == {"end"}
    assert table["total"].sum() == raw["break_strain"].size
    assert table["strain_limit"].iloc[0] == pytest.approx(raw["strain"][-1])
    assert "none broken by the peak" in fig.axes[0].get_title()


def test_no_breaks_gives_empty_histograms(tiny_bonded_run, tmp_path):
    run = Run(_edited_copy(tiny_bonded_run, tmp_path / "run.h5", no_breaks=True), case="1")
    _, t8 = fig08_broken_bonds.build_figure(run)
    assert len(t8) == len(TINY_BONDED_STRAINS) and t8["broken_total"].sum() == 0
    fig, t9 = fig09_bond_angles.build_figure(run)
    assert t9["total"].sum() == 0 and len(t9) == 9
    assert "no bond broke" in fig.axes[0].get_title()
    for script in (fig06_strength, fig07_failure):  # the others draw as before
        args = [run] if script is fig06_strength else run
        script.build_figure(args)
