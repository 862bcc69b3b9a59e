import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO, TINY_TARGET, tool_env

import fig03_compaction  # noqa: E402 (conftest puts figures/ on sys.path)
from runs import STAGE_POINTS, Run

SCRIPT = REPO / "figures" / "fig03_compaction.py"


@pytest.fixture(scope="module")
def made(tiny_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("fig03") / "fig03_compaction.pdf"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(out), str(tiny_run)],
        capture_output=True,
        text=True,
        timeout=300,
        env=tool_env(),
    )
    assert proc.returncode == 0, proc.stderr
    return out


def test_writes_pdf_png_and_csv(made):
    pdf, png, csv = made, made.with_suffix(".png"), made.with_suffix(".csv")
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert csv.stat().st_size > 0


def test_axes_and_series(tiny_run):
    fig, table = fig03_compaction.build_figure([Run(tiny_run, case="1")])
    (ax,) = fig.axes
    assert "packing" in ax.get_xlabel()
    assert "MPa" in ax.get_ylabel()

    lines = ax.get_lines()
    assert [line.get_linestyle() for line in lines] == ["-", "--"]  # loading, unloading
    assert len({line.get_color() for line in lines}) == 1  # one colour per case
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(f"{TINY_TARGET:.3f}" in t for t in legend)

    for line in lines:
        x = np.asarray(line.get_xdata(), dtype=float)
        assert x.size >= 2
        assert np.all((x > 0.2) & (x < 0.8)), (x.min(), x.max())

    loading = table[table["series"] == "loading"]
    assert loading["packing"].iloc[-1] == pytest.approx(TINY_TARGET, abs=0.01)
    assert loading["pressure_mpa"].max() > 0


def test_marks_stage_points_of_case_1(tiny_run):
    _, table = fig03_compaction.build_figure([Run(tiny_run, case="1")])
    marked = set(table["series"]) & set(STAGE_POINTS)
    # A needs a fill looser than 0.525; the others every compaction to 0.702 passes.
    assert {"B", "C", "D"} <= marked
    points = table.set_index("series")
    assert points.loc["C", "packing"] == pytest.approx(TINY_TARGET, abs=0.01)


def test_other_cases_carry_no_stage_points(tiny_run):
    _, table = fig03_compaction.build_figure([Run(tiny_run, case="2")])
    assert not set(table["series"]) & set(STAGE_POINTS)


def test_marks_the_published_pressure_at_the_target(tiny_run):
    """Table 2 of He et al. (2015) at the case's target packing, for a case of Table 2 with the
    published target only (the tiny scene's 0.702 is case 1's)."""
    sys.path.insert(0, str(REPO / "studies"))
    import published  # noqa: PLC0415

    fig, table = fig03_compaction.build_figure([Run(tiny_run, case="1")])
    row = table[table["series"] == "published"]
    assert len(row) == 1
    assert row["packing"].iloc[0] == published.TABLE2["1"]["packing"]
    assert row["pressure_mpa"].iloc[0] == pytest.approx(published.TABLE2["1"]["pressure_pa"] / 1e6)
    (marker,) = [c for c in fig.axes[0].collections if str(c.get_gid()).startswith("published")]
    np.testing.assert_allclose(marker.get_offsets()[0], [0.702, 31.60])
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "He et al. (2015), Table 2" in legend
    # case 2's published target is 0.678, not the run's 0.702: nothing marked
    _, table = fig03_compaction.build_figure([Run(tiny_run, case="2")])
    assert "published" not in set(table["series"])
