"""Figs. 4 and 5 and the compaction table, on real solver output of the tiny scene."""
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection, QuadMesh

from conftest import REPO, TINY_TARGET, tool_env

import fig04_density  # noqa: E402 (conftest puts figures/ on sys.path)
import fig05_forces  # noqa: E402
from runs import STAGE_POINTS, Run

FIGURES = REPO / "figures"
TABLE_SCRIPT = REPO / "studies" / "summarise_compaction.py"
# A needs a fill looser than 0.525; the others every compaction to 0.702 passes.
ALWAYS = ["B", "C", "D"]


def _script(script, out, *runs):
    proc = subprocess.run(
        [sys.executable, str(script), str(out), *map(str, runs)],
        capture_output=True,
        text=True,
        timeout=300,
        env=tool_env(),
    )
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope="module", params=["fig04_density", "fig05_forces"])
def made(request, tiny_run, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / f"{request.param}.pdf"
    return _script(FIGURES / f"{request.param}.py", out, tiny_run)


def test_writes_pdf_png_and_csv(made):
    assert made.read_bytes()[:5] == b"%PDF-"
    assert made.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(pd.read_csv(made.with_suffix(".csv"))) > 0


def test_fig04_maps_and_profiles(tiny_run):
    run = Run(tiny_run, case="1")
    fig, table = fig04_density.build_figure(run)
    stages = list(dict.fromkeys(table["stage"]))
    assert set(ALWAYS) <= set(stages) and set(stages) <= set(STAGE_POINTS)

    # Map panels carry a stage title; the colour bar's axes (also a QuadMesh) none.
    maps = [ax for ax in fig.axes if ax.get_title() and any(isinstance(c, QuadMesh) for c in ax.collections)]
    assert [ax.get_title().split()[0] for ax in maps] == stages  # one r-z map per stage
    assert all("r [mm]" in ax.get_xlabel() for ax in maps)
    assert "z" in maps[0].get_ylabel()
    (profile,) = [ax for ax in fig.axes if ax.get_lines() and "packing" in ax.get_ylabel()]
    assert "height" in profile.get_xlabel()
    assert [t.get_text() for t in profile.get_legend().get_texts()] == stages

    assert set(table["panel"]) == {"a", "b"}
    phi = table["packing"].to_numpy()
    assert np.all(np.isfinite(phi)) and np.all((phi > 0.05) & (phi < 0.95)), (phi.min(), phi.max())
    # The volume-weighted mean of the layers is the solver's mean packing (same sphere volumes,
    # same column), up to the volume pushed past the die wall by overlaps and the sampling.
    prof = table[table["panel"] == "b"]
    for stage in set(stages) - {"D"}:  # D's column ends at the highest particle, not the punch
        part = prof[prof["stage"] == stage]
        mean = np.average(part["packing"], weights=part["z_hi_m"] - part["z_lo_m"])
        expected = float(run.snapshot_attrs[STAGE_POINTS[stage]]["packing"])
        assert mean == pytest.approx(expected, rel=0.03), stage
    c = prof[prof["stage"] == "C"]
    assert c["z_hi_m"].max() == pytest.approx(float(run.snapshot_attrs["compact_end"]["top_z"]))


def test_fig05_network_and_distribution(tiny_run):
    fig, table = fig05_forces.build_figure(Run(tiny_run, case="1"))
    stages = list(dict.fromkeys(table["stage"]))
    assert set(ALWAYS) <= set(stages) and set(stages) <= set(STAGE_POINTS)

    networks = [ax for ax in fig.axes
                if ax.get_title() and any(isinstance(c, LineCollection) for c in ax.collections)]
    assert [ax.get_title().split()[0] for ax in networks] == stages
    for ax in networks:
        (lines,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        f = np.asarray(lines.get_array())
        # a thin section of a 180-particle die holds only a handful of chains
        assert len(lines.get_segments()) == f.size > 0
        assert np.all(f > 0)

    (pf,) = [ax for ax in fig.axes if ax.get_yscale() == "log"]
    assert "f" in pf.get_xlabel() and "P(f)" in pf.get_ylabel()
    assert [t.get_text() for t in pf.get_legend().get_texts()] == stages

    counts = table[table["panel"] == "a"].set_index("stage")
    bins = table[table["panel"] == "b"]
    for stage in stages:
        part = bins[bins["stage"] == stage]
        width = part["f_hi"] - part["f_lo"]
        assert (part["pdf"] * width).sum() == pytest.approx(1.0)  # a normalised distribution
        assert part["count"].sum() == counts.loc[stage, "n_contacts"]
        # <f> = 1 by construction: the bin-centre mean is within half a bin of it.
        mid = 0.5 * (part["f_lo"] + part["f_hi"])
        assert np.average(mid, weights=part["count"]) == pytest.approx(1.0, abs=fig05_forces.F_BIN)
        assert 0 < counts.loc[stage, "n_segments"] <= counts.loc[stage, "n_contacts"]
        assert counts.loc[stage, "mean_fn_n"] > 0


def test_compaction_table(tiny_run, tmp_path):
    out = _script(TABLE_SCRIPT, tmp_path / "compaction.csv", tiny_run)
    table = pd.read_csv(out)
    assert len(table) == 1
    row = table.iloc[0]
    expected = [
        "case", "target_packing", "packing_reached", "consolidation_pressure_pa",
        "upper_punch_force_n", "inertial_number_max", "energy_ratio_max",
        "inertial_number_at_target", "energy_ratio_at_target", "packing_after_unloading",
        "wall_time_fill_s", "wall_time_compact_s", "wall_time_unload_s", "wall_time_total_s",
    ]
    assert set(expected) <= set(table.columns)
    values = row[expected].to_numpy(dtype=float)
    assert np.all(np.isfinite(values)), dict(zip(expected, values))
    assert row["case"] == 1
    assert row["target_packing"] == pytest.approx(TINY_TARGET)
    assert row["packing_reached"] == pytest.approx(TINY_TARGET, abs=0.01)
    assert row["consolidation_pressure_pa"] > 0
    die_area = np.pi / 4 * float(Run(tiny_run).attrs["die_diameter"]) ** 2
    assert row["upper_punch_force_n"] == pytest.approx(row["consolidation_pressure_pa"] * die_area, rel=1e-4)
    assert row["packing_after_unloading"] < row["packing_reached"]
    assert row["inertial_number_max"] >= row["inertial_number_at_target"] > 0
    stage_sum = row[["wall_time_fill_s", "wall_time_compact_s", "wall_time_unload_s"]].sum()
    assert 0 < stage_sum <= row["wall_time_total_s"] * 1.01
