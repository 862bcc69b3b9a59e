"""The stability map (studies/stability_map.py) on its quick subset, and Fig. 13 drawn from it.

The quick subset runs the stiffest bond contrast (Y_b = 20 Y) and the deepest compaction (target
packing 0.80) at fraction 1.0, at 1.5 and 5 without the override (refused) and with it. Expected:
fraction 1.0 finishes stable in both; 1.5 and 5 without the override are refused naming
time_step.fraction; 5 with the override stops with exit 3 and leaves no file but its scene. The
script itself fails when an accepted run stops (checked with a stand-in solver that always
stops). A few seconds of solver time on one thread.
"""
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from conftest import REPO, tool_env

import fig13_stability_map  # noqa: E402 (conftest puts figures/ on sys.path)

SCRIPT = REPO / "studies" / "stability_map.py"
FIGURE = REPO / "figures" / "fig13_stability_map.py"
OUTCOMES = {"refused", "stable", "stopped", "unstable_silent"}


def run_map(dem, out, workdir, timeout=300):
    return subprocess.run(
        [sys.executable, str(SCRIPT), "--dem", str(dem), "--out", str(out), "--quick",
         "--workdir", str(workdir)],
        capture_output=True, text=True, timeout=timeout, env=tool_env(),
    )


def run_dir(workdir, row):
    if row["panel"] == "contrast":
        cell = f"c{float(row['contrast']):g}"
    else:
        cell = f"p{float(row['target_packing']):.2f}"
    suffix = "_override" if row["override"] else ""
    return workdir / row["panel"] / f"{cell}_f{float(row['fraction']):g}{suffix}"


@pytest.fixture(scope="module")
def quick(dem, tmp_path_factory):
    base = tmp_path_factory.mktemp("stability_map")
    out, workdir = base / "stability_map.csv", base / "runs"
    proc = run_map(dem, out, workdir)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return {"csv": out, "table": read_table(out), "workdir": workdir, "stdout": proc.stdout}


def read_table(path):
    """The CSV as text, override a bool and fraction a number."""
    table = pd.read_csv(path, dtype=str, keep_default_na=False)
    table["override"] = table["override"] == "true"
    table["fraction"] = table["fraction"].astype(float)
    return table


def pick(table, panel, fraction, override):
    rows = table[(table["panel"] == panel) & (table["fraction"] == fraction)
                 & (table["override"] == override)]
    assert len(rows) == 1, (panel, fraction, override, rows)
    return rows.iloc[0]


def test_one_row_per_run_with_every_column(quick):
    t = quick["table"]
    # per panel: 1.0 once, 1.5 and 5 with and without the override
    assert len(t) == 10
    assert sorted(t["panel"].unique()) == ["contrast", "overlap"]
    for column in ["panel", "fraction", "contrast", "target_packing", "overlap_depth_max",
                   "overlap_depth_p99", "override", "exit_code", "outcome", "dt_limit",
                   "dt_crit", "wall_s", "diagnostic"]:
        assert column in t.columns, column
    assert set(t["outcome"]) <= OUTCOMES, set(t["outcome"])
    assert (t["wall_s"].astype(float) > 0).all()
    assert "boundary" in quick["stdout"]


def test_fraction_one_at_the_stiffest_contrast_and_deepest_overlap_is_stable(quick):
    t = quick["table"]
    bonded = pick(t, "contrast", 1.0, False)
    assert bonded["outcome"] == "stable", bonded["diagnostic"]
    assert int(bonded["exit_code"]) == 0 and bonded["output_written"] == "true"
    assert float(bonded["contrast"]) == 20.0
    # the bonds set the step of the compression; the run used exactly dt_crit
    assert "bond" in bonded["dt_limit"] and bonded["dt_crit_source"] == "output"
    assert float(bonded["dt"]) == pytest.approx(float(bonded["dt_crit"]), rel=1e-12)
    assert int(bonded["bonds_created"]) > 50 and int(bonded["spontaneous_breaks"]) == 0

    deep = pick(t, "overlap", 1.0, False)
    assert deep["outcome"] == "stable", deep["diagnostic"]
    assert float(deep["target_packing"]) == 0.80
    assert "contact" in deep["dt_limit"]
    # deep plastic overlaps: beyond R* for the deepest pairs, below the smaller radius for all
    assert float(deep["overlap_depth_max"]) > 1.0
    assert 0 < float(deep["overlap_depth_p99"]) <= float(deep["overlap_depth_max"])
    assert float(deep["overlap_rmin_max"]) < 1.0
    assert float(deep["result"]) > 10  # MPa at the target packing


@pytest.mark.parametrize("panel", ["contrast", "overlap"])
@pytest.mark.parametrize("fraction", [1.5, 5.0])
def test_above_one_without_override_is_refused_naming_the_key(quick, panel, fraction):
    row = pick(quick["table"], panel, fraction, False)
    assert row["outcome"] == "refused" and int(row["exit_code"]) == 2
    assert "time_step.fraction" in row["diagnostic"] and "dt_crit" in row["diagnostic"]
    m = re.search(r"time_step\.fraction = '([0-9.e+-]+)'", row["diagnostic"])
    assert m and float(m.group(1)) == fraction, row["diagnostic"]
    assert row["output_written"] == "false"
    assert sorted(p.name for p in run_dir(quick["workdir"], row).iterdir()) == ["scene.yaml"]


@pytest.mark.parametrize("panel", ["contrast", "overlap"])
def test_large_fraction_with_override_stops_and_leaves_no_output(quick, panel):
    row = pick(quick["table"], panel, 5.0, True)
    assert row["outcome"] == "stopped" and int(row["exit_code"]) == 3
    assert re.search(r"numerical instability at step \d+", row["diagnostic"]), row["diagnostic"]
    assert re.search(r"particle id \d+", row["diagnostic"]), row["diagnostic"]
    assert row["output_written"] == "false"
    assert sorted(p.name for p in run_dir(quick["workdir"], row).iterdir()) == ["scene.yaml"]
    # five times the critical step breaks the die compaction already, before any bond exists
    assert row["stopped_stage"].startswith("compact"), row["stopped_stage"]


def test_no_accepted_run_blew_up(quick):
    t = quick["table"]
    accepted = t[(t["fraction"] <= 1) & ~t["override"]]
    assert len(accepted) == 2
    assert (accepted["outcome"] == "stable").all(), accepted[["panel", "diagnostic"]]
    above = t[t["fraction"] > 1]
    assert (above[~above["override"]]["outcome"] == "refused").all()
    assert set(above[above["override"]]["outcome"]) <= {"stable", "stopped", "unstable_silent"}


def test_fails_loudly_when_an_accepted_run_stops(tmp_path):
    """A stand-in solver that stops every run: the accepted runs are `stopped`, and the script
    exits non-zero naming them, after writing the CSV."""
    fake = tmp_path / "dem"
    fake.write_text(
        "#!/bin/sh\n"
        'if [ "$1" = check ]; then exit 0; fi\n'
        'echo "dem: stopped, no output written: numerical instability at step 7 '
        '(t = 1e-07 s, dt = 1e-08 s): particle id 3 moved 1e-06 m in one step" >&2\n'
        "exit 3\n"
    )
    fake.chmod(0o755)
    out = tmp_path / "map.csv"
    proc = run_map(fake, out, tmp_path / "runs", timeout=120)
    assert proc.returncode != 0
    assert "FAILED" in proc.stderr and "stopped" in proc.stderr, proc.stderr
    assert "fraction=1.0 override=False" in proc.stderr, proc.stderr
    t = read_table(out)
    accepted = t[~t["override"]]
    assert set(accepted[accepted["fraction"] <= 1]["outcome"]) == {"stopped"}
    # a fraction above 1 that the stand-in did not refuse is an error, not a refusal
    assert set(accepted[accepted["fraction"] > 1]["outcome"]) == {"error"}


@pytest.fixture(scope="module")
def drawn(quick, tmp_path_factory):
    pdf = tmp_path_factory.mktemp("fig13") / "fig13_stability_map.pdf"
    proc = subprocess.run([sys.executable, str(FIGURE), str(pdf), str(quick["csv"])],
                          capture_output=True, text=True, timeout=300, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    return pdf


def test_figure_writes_pdf_png_and_csv(drawn, quick):
    assert drawn.read_bytes()[:5] == b"%PDF-"
    assert drawn.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = pd.read_csv(drawn.with_suffix(".csv"))
    markers = table[~table["series"].isin(["first_stop", "first_not_stable"])]
    assert len(markers) == len(quick["table"])  # one marker per run
    assert set(table["series"]) >= {"stable", "refused", "stopped:override", "first_stop"}


def test_figure_axes_and_series(quick):
    fig, table = fig13_stability_map.build_figure(fig13_stability_map.read(quick["csv"]))
    ax_a, ax_b = fig.axes[:2]
    for ax in (ax_a, ax_b):
        assert "fraction" in ax.get_xlabel()
        assert ax.get_xscale() == "log"
    assert "contrast" in ax_a.get_ylabel() and ax_a.get_yscale() == "log"
    assert "overlap" in ax_b.get_ylabel() and "R^*" in ax_b.get_ylabel()
    for letter, ax in (("a", ax_a), ("b", ax_b)):
        lines = {line.get_gid(): line for line in ax.get_lines()}
        for gid in ["stable", "refused", "stopped:override", "refusal_line", "first_stop"]:
            assert f"{letter}:{gid}" in lines, (letter, sorted(lines))
        assert list(lines[f"{letter}:refusal_line"].get_xdata()) == [1.0, 1.0]
        stable = np.asarray(lines[f"{letter}:stable"].get_xdata(), dtype=float)
        assert np.all(stable <= 1.0)  # the accepted runs
        refused = np.asarray(lines[f"{letter}:refused"].get_xdata(), dtype=float)
        assert sorted(refused) == [1.5, 5.0]
        np.testing.assert_allclose(lines[f"{letter}:first_stop"].get_xdata(), [5.0])
    # panel (b) plots the depth reached, not the target packing
    deep = pick(quick["table"], "overlap", 1.0, False)
    stable_b = [line for line in ax_b.get_lines() if line.get_gid() == "b:stable"][0]
    np.testing.assert_allclose(np.asarray(stable_b.get_ydata(), dtype=float),
                               float(deep["overlap_depth_max"]))
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("stable" in s for s in legend) and any("refused" in s for s in legend)
    assert any("override" in s for s in legend)
    markers = table[~table["series"].isin(["first_stop", "first_not_stable"])]
    assert len(markers) == len(quick["table"])
    assert (table["series"] == "first_stop").sum() == 2
