import subprocess
import sys

import pytest

from conftest import REPO, tool_env


def snakemake(*args, timeout=1800):
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=tool_env(),
    )


def test_smoke_profile_end_to_end(dem, tmp_path):
    proc = snakemake("-j2", "--config", "profile=smoke", f"results={tmp_path}")
    assert proc.returncode == 0, proc.stderr[-4000:]
    fig = tmp_path / "smoke" / "figures" / "fig03_compaction.pdf"
    assert fig.is_file() and fig.stat().st_size > 0
    assert fig.with_suffix(".png").stat().st_size > 0
    assert (tmp_path / "smoke" / "case1" / "run.h5").is_file()


@pytest.mark.skip(reason="not yet: a case row added with --config must yield new targets")
def test_added_case_row_yields_new_targets():
    pass
