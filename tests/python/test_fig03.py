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
