"""The time-step ablation (studies/ablation.smk, summarise_ablation.py, Fig. 14) on a tiny bed,
and the limit fit it uses (studies/convergence.py).

A config overlay defines a 120-particle profile, an accuracy-cost study of the time step and an
ablation of two variants (the profile's physics, and the I|w|/dt rolling cap) at two factors and
two seeds. Checks: the unchanged variant shares the accuracy-cost study's runs, a variant's scene
carries its changes and the scaled step, the tables pool the seeds, and the figure plots every
variant and output.
"""
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO, tool_env
from test_fidelity import OUTPUTS, OVERLAY, snakemake

sys.path.insert(0, str(REPO / "studies"))
import convergence  # noqa: E402

ABLATION = {
    "control": "time_step",
    "factors": [1.0, 0.5],
    "seeds": [1, 2],
    "variants_in_study": ["paper", "rolling_step_cap"],
    "variants": {
        "paper": {},
        "rolling_step_cap": {"contact.rolling_regularisation": "step_cap"},
    },
}


@pytest.fixture(scope="module")
def study(dem, tmp_path_factory):
    out = tmp_path_factory.mktemp("ablation")
    overlay = out / "overlay.yaml"
    overlay.write_text(yaml.safe_dump({**OVERLAY, "ablation": ABLATION}))
    targets = (f"{out}/tiny/figures/fig14_ablation.pdf", f"{out}/tiny/tables/fidelity.csv")
    args = (*targets, "--configfile", "studies/config.yaml", str(overlay), "--config",
            "profile=tiny", f"results={out}")
    dry = snakemake("-n", *args)
    assert dry.returncode == 0, dry.stdout + dry.stderr
    proc = snakemake("-j2", *args)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return out / "tiny", dry.stdout


def test_the_unchanged_variant_shares_the_accuracy_cost_runs(study):
    base, dry = study
    rules = dry.splitlines()
    # rolling_step_cap: 2 factors x 2 seeds; paper: the study's own runs (base seed 2,
    # time_step x0.5 seeds 1-2; base seed 1 is case 1's run), with the study's skin x2 (2)
    assert len([l for l in rules if l.startswith("rule ablation_run:")]) == 4
    assert len([l for l in rules if l.startswith("rule fidelity_run:")]) == 5
    assert not (base / "ablation/paper").exists()


def test_variant_scene_carries_its_changes_and_the_step(study):
    base, _ = study
    scene = yaml.safe_load((base / "ablation/rolling_step_cap/0.5/seed2/scene.yaml").read_text())
    assert scene["contact"]["rolling_regularisation"] == "step_cap"
    assert scene["time_step"]["fraction"] == pytest.approx(0.1)
    assert scene["seed"] == 2


def test_tables_pool_seeds_per_variant(study):
    base, _ = study
    runs = pd.read_csv(base / "tables/ablation_runs.csv")
    assert len(runs) == 8
    t = pd.read_csv(base / "tables/ablation.csv")
    assert sorted(zip(t["variant"], t["factor"])) == [
        ("paper", 0.5), ("paper", 1.0), ("rolling_step_cap", 0.5), ("rolling_step_cap", 1.0)]
    assert (t["n_seeds"] == 2).all()
    for x in OUTPUTS:
        assert np.isfinite(t[x]).all()
        # a limit wherever the fit converges (two steps only: a significant slope gives none)
        assert (np.isfinite(t[f"{x}_limit"]) == t[f"{x}_converging"].astype(bool)).all()
        finest = t[t["factor"] == 0.5]
        assert (finest[f"{x}_change"] == 0).all()
    # the change is the seed-mean difference from the variant's finest step, relative to it
    sc = runs[runs["variant"] == "rolling_step_cap"]
    m = sc.groupby("factor")["consolidation_pressure_pa"].mean()
    row = t[(t["variant"] == "rolling_step_cap") & (t["factor"] == 1.0)].iloc[0]
    # (the tables hold 6 digits: each pressure to 5e-7 of itself, their difference to ~1e-6)
    assert row["consolidation_pressure_pa_change"] == pytest.approx((m[1.0] - m[0.5]) / m[0.5],
                                                                    rel=1e-4, abs=2e-6)
    # the paper variant's runs are the accuracy-cost study's: the same numbers
    fid = pd.read_csv(base / "tables/fidelity_runs.csv")
    fid = fid[fid["control"] == "time_step"].sort_values(["factor", "seed"])
    pap = runs[runs["variant"] == "paper"].sort_values(["factor", "seed"])
    assert list(pap["consolidation_pressure_pa"]) == pytest.approx(
        list(fid["consolidation_pressure_pa"]), rel=1e-12)


def test_figure_plots_every_variant_and_output(study):
    base, _ = study
    fig = base / "figures/fig14_ablation.pdf"
    assert fig.stat().st_size > 5000 and fig.with_suffix(".png").is_file()
    plotted = pd.read_csv(fig.with_suffix(".csv"))
    assert set(plotted["variant"]) == {"paper", "rolling_step_cap"}
    assert set(plotted["output"]) == set(OUTPUTS)
    assert len(plotted) == 2 * 2 * 4


def test_default_ablation_expands(tmp_path):
    dry = snakemake("-n", f"{tmp_path}/smoke/tables/ablation.csv", "--config", "profile=smoke",
                    f"results={tmp_path}")
    assert dry.returncode == 0, dry.stdout + dry.stderr
    config = yaml.safe_load((REPO / "studies/config.yaml").read_text())["ablation"]
    changed = [v for v, c in config["variants"].items() if c]
    n = len([l for l in dry.stdout.splitlines() if l.startswith("rule ablation_run:")])
    assert n == len(changed) * len(config["factors"]) * len(config["seeds"])


def test_fit_limit_finds_the_order_and_the_limit():
    rng = np.random.default_rng(3)
    h = np.repeat([0.05, 0.1, 0.2, 0.4, 0.8], 3)
    x = 10.0 + 3.0 * h**2 + rng.normal(0, 0.01, h.size)
    f = convergence.fit_limit(h, x)
    assert f["trend"] and f["order"] == pytest.approx(2.0, abs=0.2)
    assert f["limit"] == pytest.approx(10.0, abs=3 * f["limit_se"] + 0.01)
    x1 = 10.0 - 2.0 * h + rng.normal(0, 0.01, h.size)
    f1 = convergence.fit_limit(h, x1)
    assert f1["order"] == pytest.approx(1.0, abs=0.15) and f1["limit"] == pytest.approx(10.0, abs=0.05)
    # no trend beyond the scatter: the limit is the mean, no order
    flat = 10.0 + rng.normal(0, 0.5, h.size)
    f2 = convergence.fit_limit(h, flat)
    assert not f2["trend"] and math.isnan(f2["order"])
    assert f2["limit"] == pytest.approx(flat.mean())
    # a trend too slow for any consistent scheme: not converging, no limit
    slow = 10.0 + 3.0 * h**0.2 + rng.normal(0, 0.01, h.size)
    f3 = convergence.fit_limit(h, slow)
    assert f3["trend"] and not f3["converging"] and math.isnan(f3["limit"])
    assert f["converging"] and f2["converging"]
    # too little to fit
    assert math.isnan(convergence.fit_limit([0.1, 0.1], [1.0, 2.0])["limit"])
    # a trend over two settings only: no order, so no limit (floating-point ties used to pick one)
    two = convergence.fit_limit([0.5, 0.5, 1.0, 1.0], [33.99, 33.75, 34.29, 34.09])
    assert two["trend"] and math.isnan(two["order"]) and math.isnan(two["limit"])
    assert not two["converging"]
