"""scripts/compare_reference.py against the committed smoke reference (docs/reference/smoke/):
an identical copy, copies with a value moved within and beyond the seed scatter, a table, row or
column taken away, bad input; and a rerun of the smoke cases and sweeps checked against it."""
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from conftest import REPO, tool_env

SCRIPT = REPO / "scripts" / "compare_reference.py"
REFERENCE = REPO / "docs" / "reference" / "smoke"
TABLES = ["compaction.csv", "strength.csv", "sweep_lambda.csv", "sweep_sigma_b.csv"]


def compare(result, reference=REFERENCE, *extra):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(result), str(reference), *extra],
                          capture_output=True, text=True, timeout=120, env=tool_env())
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture
def copy(tmp_path):
    """A copy of the reference, as a result directory (tables/ in it)."""
    dst = tmp_path / "smoke"
    shutil.copytree(REFERENCE / "tables", dst / "tables")
    return dst


def edit(result, table, column, row, fn):
    """Applies fn to one cell of a table of `result`, written back with its other cells as
    they were (read and written as text)."""
    path = result / "tables" / table
    t = pd.read_csv(path, dtype=str, keep_default_na=False)
    t.loc[row, column] = fn(t.loc[row, column])
    t.to_csv(path, index=False)
    return path


def line_of(out, table, column):
    (line,) = [x for x in out.splitlines() if x.startswith(f"{table} {column}:")]
    return line


def test_the_reference_is_committed_with_its_provenance():
    for name in TABLES:
        assert (REFERENCE / "tables" / name).is_file(), name
    prov = (REFERENCE / "provenance.json").read_text()
    for key in ("git_revision", "cpu_model", "date_utc", "wall_time_s"):
        assert key in prov


def test_identical_copy_is_equal_bits(copy):
    rc, out, err = compare(copy)
    assert rc == 0, out + err
    assert line_of(out, "strength.csv", "strength_pa") == "strength.csv strength_pa: equal bits"
    assert "different" not in out.replace("no quantity different", "")
    assert "wall_time_total_s: not compared (run time)" in out


def test_a_value_beyond_the_scatter_is_different(copy):
    edit(copy, "strength.csv", "strength_pa", 1, lambda v: repr(1.5 * float(v)))
    rc, out, _ = compare(copy)
    assert rc == 1
    line = line_of(out, "strength.csv", "strength_pa")
    assert line.startswith("strength.csv strength_pa: different")
    assert "[case=2]" in out and "+50 %" in out
    assert line_of(out, "strength.csv", "strain_at_peak").endswith("equal bits")


def test_a_value_within_the_scatter_passes(copy):
    # the smoke profile's strength scatter is several per cent (docs/figures/fidelity.csv)
    edit(copy, "sweep_lambda.csv", "strength_pa", 0, lambda v: repr(1.01 * float(v)))
    rc, out, _ = compare(copy)
    assert rc == 0, out
    assert line_of(out, "sweep_lambda.csv", "strength_pa").startswith(
        "sweep_lambda.csv strength_pa: within seed scatter")
    # without a scatter table the same change is different
    rc, out, _ = compare(copy, REFERENCE, "--scatter", "none")
    assert rc == 1
    assert line_of(out, "sweep_lambda.csv", "strength_pa").startswith(
        "sweep_lambda.csv strength_pa: different")


def test_the_paper_reference_is_judged_with_its_own_seed_scatter(tmp_path):
    """The paper profile's reference: checked with the two-seed scatter of the study at the
    paper's scale (its provenance names the profile), not the 300-particle study's; a 5 %
    strength change is beyond twice the paper's (1.7 %), within twice the smoke one (14 %)."""
    paper = REPO / "docs" / "reference" / "paper"
    dst = tmp_path / "paper"
    shutil.copytree(paper / "tables", dst / "tables")
    rc, out, _ = compare(dst, paper)
    assert rc == 0, out
    assert "fidelity_at_scale.csv (2 seeds)" in out
    edit(dst, "sweep_lambda.csv", "strength_pa", 0, lambda v: repr(1.05 * float(v)))
    rc, out, _ = compare(dst, paper)
    assert rc == 1, out
    assert line_of(out, "sweep_lambda.csv", "strength_pa").startswith(
        "sweep_lambda.csv strength_pa: different")
    rc, out, _ = compare(dst, paper, "--scatter", str(REPO / "docs" / "figures" / "fidelity.csv"))
    assert rc == 0, out


def test_a_quantity_without_a_known_scatter_must_be_equal(copy):
    edit(copy, "compaction.csv", "packing_after_unloading", 0, lambda v: repr(float(v) * 1.0001))
    rc, out, _ = compare(copy)
    assert rc == 1
    assert "no seed scatter known" in line_of(out, "compaction.csv", "packing_after_unloading") \
        + out


def test_run_times_are_not_compared(copy):
    edit(copy, "compaction.csv", "wall_time_total_s", 0, lambda v: repr(2.0 * float(v)))
    rc, out, _ = compare(copy)
    assert rc == 0, out


def test_missing_table_row_or_column_fails(copy):
    (copy / "tables" / "sweep_sigma_b.csv").unlink()
    rc, out, _ = compare(copy)
    assert rc == 1 and "sweep_sigma_b.csv: different: table missing" in out

    path = copy / "tables" / "strength.csv"
    t = pd.read_csv(path, dtype=str, keep_default_na=False)
    t.drop(columns=["strain_at_peak"]).to_csv(path, index=False)
    rc, out, _ = compare(copy)
    assert rc == 1 and "strength.csv strain_at_peak: different: column missing" in out

    t.iloc[:2].to_csv(path, index=False)
    rc, out, _ = compare(copy)
    assert rc == 1 and "strength.csv row {'case': '3'}: different: row missing" in out


def test_bad_input_is_named(tmp_path):
    rc, _, err = compare(tmp_path / "nowhere")
    assert rc == 2 and "nowhere" in err and "tables/" in err
    (tmp_path / "empty" / "tables").mkdir(parents=True)
    rc, _, err = compare(tmp_path / "x", tmp_path / "empty")
    assert rc == 2
    rc, _, err = compare(REFERENCE, tmp_path / "empty")
    assert rc == 2 and "no tables" in err
    rc, _, err = compare(REFERENCE, REFERENCE, "--scatter", str(tmp_path / "none.csv"))
    assert rc == 2 and "none.csv" in err


def test_smoke_rerun_matches_the_reference(dem, tmp_path):
    """The smoke cases and sweeps rerun from scratch (about 3 min on 2 cores), their tables
    checked against the committed reference."""
    targets = [str(tmp_path / "smoke" / "tables" / n) for n in TABLES]
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-j2", *targets, "--config",
                           "profile=smoke", f"results={tmp_path}"],
                          cwd=REPO, capture_output=True, text=True, timeout=1800, env=tool_env())
    assert proc.returncode == 0, proc.stderr[-4000:]
    rc, out, err = compare(tmp_path / "smoke")
    assert rc == 0, out + err
