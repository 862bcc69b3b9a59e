"""Figs. 10 and 11 (bond sweeps) and the paper (generated LaTeX inputs, latexmk) on a tiny sweep
of real solver runs: the tiny bonded scene with three bond settings, (lambda, sigma_b) =
(0.68, 15 MPa) -- a point of both sweeps and the one case --, (0.68, 5 MPa) and (0.4, 15 MPa).
Expected numbers are read from the run files with h5py here, not through the scripts' readers."""
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd
import pytest

from conftest import DEM, REPO, TINY_BONDED_SCENE, tool_env

import fig10_sweep_curves  # noqa: E402 (conftest puts figures/ on sys.path)
import fig11_sweep_strength  # noqa: E402
from runs import Run

FIGURES = REPO / "figures"
PAPER = REPO / "paper"
BASE = (0.68, 15.0e6)
POINTS = {"lambda": [(0.4, 15.0e6), BASE], "sigma_b": [(0.68, 5.0e6), BASE]}
KEYS = {"lambda": "bonds.radius_multiplier", "sigma_b": "bonds.strength"}


def _scene(lam, sigma_b):
    text = TINY_BONDED_SCENE.replace(
        "bonds:\n", f"bonds:\n  radius_multiplier: {lam}\n  strength: {sigma_b:.1e}\n", 1)
    assert text != TINY_BONDED_SCENE
    return text


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A tiny result set: case1/run.h5 and sweeps/<sweep>/<value>/run.h5 (with manifests); the
    three distinct runs run side by side, one thread each."""
    if not DEM.is_file():
        pytest.fail(f"{DEM} is missing: build it first (scripts/test.sh does)")
    root = tmp_path_factory.mktemp("paper_results") / "tiny"
    settings = sorted({p for pts in POINTS.values() for p in pts})
    dirs = {s: root / "runs" / f"{s[0]:g}_{s[1]:g}" for s in settings}
    procs = []
    for s, d in dirs.items():
        d.mkdir(parents=True)
        (d / "scene.yaml").write_text(_scene(*s))
        procs.append(subprocess.Popen(
            [str(DEM), "run", str(d / "scene.yaml"), "-o", str(d / "run.h5"), "--threads", "1",
             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=tool_env()))
    for p in procs:
        out, _ = p.communicate(timeout=600)
        assert p.returncode == 0, out

    def place(src, dest):
        dest.mkdir(parents=True)
        for name in ("run.h5", "run.manifest.json"):
            shutil.copy(src / name, dest / name)
        return dest / "run.h5"

    sweeps = {}
    for sweep, pts in POINTS.items():
        value = {"lambda": 0, "sigma_b": 1}[sweep]
        sweeps[sweep] = [place(dirs[s], root / "sweeps" / sweep / f"{s[value]:g}") for s in pts]
    return {"root": root, "case": place(dirs[BASE], root / "case1"), "sweeps": sweeps}


def _raw(path):
    with h5py.File(path, "r") as f:
        comp = f["timeseries/compress"]
        # the study's stress: over the compact's section, not the die's (the solver's): the
        # radial spring-back of the 90th percentile of the centres' distance from the axis
        def q90(snap):
            x = f[f"snapshots/{snap}/position"][()]
            return float(np.quantile(np.hypot(x[:, 0], x[:, 1]), 0.9))

        ratio = (q90("compact_end") / q90("bond_end")) ** 2
        return {
            "strain": comp["strain"][()],
            "stress": comp["stress"][()] * ratio,
            "strength": float(comp.attrs["strength"]) * ratio,
            "strain_at_peak": float(comp.attrs["strain_at_peak"]),
            "lambda": float(f["bonds"].attrs["radius_multiplier"]),
            "sigma_b": float(f["bonds"].attrs["strength"]),
        }


def _script(name, out, results):
    proc = subprocess.run(
        [sys.executable, str(FIGURES / f"{name}.py"), str(out),
         "--lambda", *map(str, results["sweeps"]["lambda"]),
         "--sigma-b", *map(str, results["sweeps"]["sigma_b"])],
        capture_output=True, text=True, timeout=300, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:5] == b"%PDF-"
    assert out.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return pd.read_csv(out.with_suffix(".csv"))


def _runs(results, sweep):
    return [Run(p, case="1") for p in results["sweeps"][sweep]]


@pytest.fixture(scope="module")
def figure_dir(results):
    return results["root"] / "figures"


def test_tiny_sweep_points_differ_as_set(results):
    for sweep, paths in results["sweeps"].items():
        raw = [_raw(p) for p in paths]
        assert [r["lambda"] for r in raw] == pytest.approx([p[0] for p in POINTS[sweep]])
        assert [r["sigma_b"] for r in raw] == pytest.approx([p[1] for p in POINTS[sweep]])
        assert all(r["strength"] > 0 for r in raw)


def test_fig10_files_and_table(results, figure_dir):
    table = _script("fig10_sweep_curves", figure_dir / "fig10_sweep_curves.pdf", results)
    for panel, sweep in (("a", "lambda"), ("b", "sigma_b")):
        for path in results["sweeps"][sweep]:
            raw = _raw(path)
            value = raw["lambda"] if sweep == "lambda" else raw["sigma_b"]
            rows = table[(table["panel"] == panel) & np.isclose(table["value"], value)]
            curve = rows.dropna(subset=["strain"])
            np.testing.assert_allclose(curve["strain_pct"], 100 * raw["strain"], rtol=1e-12)
            np.testing.assert_allclose(curve["stress_mpa"], raw["stress"] / 1e6, rtol=1e-12)
            peak = rows.dropna(subset=["strength_mpa"])
            assert peak["strength_mpa"].tolist() == pytest.approx([raw["strength"] / 1e6])


def test_fig10_lines_are_the_runs_curves(results):
    fig, _ = fig10_sweep_curves.build_figure(_runs(results, "lambda"), _runs(results, "sigma_b"))
    axa, axb = fig.axes
    for ax, sweep in ((axa, "lambda"), (axb, "sigma_b")):
        assert ax.get_xlabel() == "axial strain [%]"
        assert ax.get_ylabel() == "axial stress [MPa]"
        lines = ax.get_lines()
        assert len(lines) == len(POINTS[sweep])
        raws = [_raw(p) for p in results["sweeps"][sweep]]
        key = "lambda" if sweep == "lambda" else "sigma_b"
        raws.sort(key=lambda r: r[key])  # plotted by increasing value
        for line, raw in zip(lines, raws):
            np.testing.assert_allclose(line.get_xdata(), 100 * raw["strain"], rtol=1e-12)
            np.testing.assert_allclose(line.get_ydata(), raw["stress"] / 1e6, rtol=1e-12)
            assert line.get_gid() == f"{sweep}:{raw[key]:g}"
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        expected = ([f"$\\lambda$ = {r['lambda']:g}" for r in raws] if sweep == "lambda"
                    else [f"$\\sigma_b$ = {r['sigma_b'] / 1e6:g} MPa" for r in raws])
        assert labels == expected


def test_fig11_points_are_the_runs_strengths(results, figure_dir):
    table = _script("fig11_sweep_strength", figure_dir / "fig11_sweep_strength.pdf", results)
    fig, _ = fig11_sweep_strength.build_figure(_runs(results, "lambda"), _runs(results, "sigma_b"))
    axes = np.array(fig.axes).reshape(2, 2)
    for col, (sweep, xlabel, divisor) in enumerate(
            (("lambda", "bond radius multiplier $\\lambda$", 1.0),
             ("sigma_b", "bond strength $\\sigma_b$ [MPa]", 1e6))):
        top, bottom = axes[0, col], axes[1, col]
        assert top.get_ylabel() == "compressive strength [MPa]"
        assert bottom.get_ylabel() == "peak strain [%]"
        assert bottom.get_xlabel() == xlabel
        key = "lambda" if sweep == "lambda" else "sigma_b"
        raws = sorted((_raw(p) for p in results["sweeps"][sweep]), key=lambda r: r[key])
        (strength_line,) = top.get_lines()
        (strain_line,) = bottom.get_lines()
        assert strength_line.get_gid() == f"{sweep}:strength"
        np.testing.assert_allclose(strength_line.get_xdata(), [r[key] / divisor for r in raws])
        np.testing.assert_allclose(strength_line.get_ydata(), [r["strength"] / 1e6 for r in raws])
        np.testing.assert_allclose(strain_line.get_ydata(),
                                   [100 * r["strain_at_peak"] for r in raws])
        rows = table[table["sweep"] == sweep]
        np.testing.assert_allclose(rows["strength_mpa"], [r["strength"] / 1e6 for r in raws])
        np.testing.assert_allclose(rows["strain_at_peak"], [r["strain_at_peak"] for r in raws])


@pytest.fixture(scope="module")
def generated(results):
    out = results["root"] / "paper" / "generated"
    cmd = [sys.executable, str(PAPER / "make_tables.py"), str(out), "--profile", "tiny",
           "--cases", str(results["case"]), "--reference", str(REPO / "studies" / "config.yaml")]
    for sweep, paths in results["sweeps"].items():
        cmd += ["--sweep", sweep, KEYS[sweep], *map(str, paths)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=tool_env())
    assert proc.returncode == 0, proc.stderr
    return out


def _macros(path):
    return dict(re.findall(r"^\\newcommand\{\\(\w+)\}\{(.*)\}", path.read_text(), re.M))


def _equals_printed(printed, exact):
    """`exact` rounds to the plain decimal `printed` (half a unit of its last digit)."""
    assert re.fullmatch(r"-?\d+(\.\d+)?", printed), printed
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(float(printed) - exact) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9)


def test_numbers_are_the_runs(results, generated):
    m = _macros(generated / "numbers.tex")
    raw = _raw(results["case"])
    assert _equals_printed(m["CaseOneStrengthMPa"], raw["strength"] / 1e6)
    assert _equals_printed(m["CaseOnePeakStrainPct"], 100 * raw["strain_at_peak"])
    with h5py.File(results["case"], "r") as f:
        pressure = float(f["timeseries/compact/pressure_top"][-1])
        created = int(f["bonds"].attrs["created"])
        particles = int(f.attrs["particles"])
    assert _equals_printed(m["CaseOneConsolidationPressureMPa"], pressure / 1e6)
    assert m["CaseOneBondsCreated"].replace("{,}", "") == str(created)
    assert m["ParticleCount"].replace("{,}", "") == str(particles)
    assert m["ProfileName"] == "tiny"
    sweep_low = _raw(results["sweeps"]["sigma_b"][0])
    assert _equals_printed(m["SweepSigmaBStrengthAtMinMPa"], sweep_low["strength"] / 1e6)
    assert m["SweepSigmaBValueMin"] == "5" and m["SweepLambdaValueMin"] == "0.4"
    for name in ("table_cases.tex", "table_sweeps.tex", "table_runtimes.tex", "table_params.tex",
                 "profile.tex"):
        text = (generated / name).read_text()
        assert "\\begin{tabular}" in text and "\\bottomrule" in text, name
    runtimes = (generated / "table_runtimes.tex").read_text()
    # One row per run: the case and the four sweep points (each ran every stage itself).
    body = runtimes.split("\\midrule\n", 1)[1].split("\\bottomrule", 1)[0].splitlines()
    assert [line.split(" & ")[0] for line in body] == [
        "case 1", "$\\lambda=0.4$", "$\\lambda=0.68$", "$\\sigma_b=5$\\,MPa",
        "$\\sigma_b=15$\\,MPa"]
    # The fidelity table sets the run against the profile `paper` (Table 1: N = 10,000).
    fidelity = (generated / "profile.tex").read_text()
    assert re.search(r"particle number \$N\$ & 180 & 10\{,\}000", fidelity), fidelity
    assert m["CaseOneStrengthMPa"] in (generated / "table_cases.tex").read_text()


def test_paper_builds(results, generated, figure_dir):
    if shutil.which("latexmk") is None or shutil.which("pdflatex") is None:
        pytest.skip("latexmk/pdflatex not installed here (scripts/setup.sh installs "
                    "texlive-latex-base texlive-latex-recommended latexmk lmodern; CI runs this)")
    # Figs. 10 and 11 from the tests above; the others are not made for the tiny set, and the
    # paper shows a note in their place.
    if not (figure_dir / "fig10_sweep_curves.pdf").is_file():
        _script("fig10_sweep_curves", figure_dir / "fig10_sweep_curves.pdf", results)
    if not (figure_dir / "fig11_sweep_strength.pdf").is_file():
        _script("fig11_sweep_strength", figure_dir / "fig11_sweep_strength.pdf", results)
    out = results["root"] / "paper" / "paper.pdf"
    proc = subprocess.run(
        [sys.executable, str(PAPER / "build_paper.py"), str(PAPER / "paper.tex"), str(generated),
         str(figure_dir), str(out)],
        capture_output=True, text=True, timeout=180, env=tool_env())
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert out.read_bytes()[:5] == b"%PDF-"
    log = (out.parent / "build" / "paper.log").read_text(errors="replace")
    assert "Undefined control sequence" not in log
    assert not re.search(r"Reference .* undefined", log)
    assert "fig10_sweep_curves.pdf" in log and "fig11_sweep_strength.pdf" in log


def test_paper_without_latex_names_the_packages(results, generated, tmp_path):
    env = tool_env()
    env["PATH"] = str(tmp_path)  # no latexmk, no pdflatex
    proc = subprocess.run(
        [sys.executable, str(PAPER / "build_paper.py"), str(PAPER / "paper.tex"), str(generated),
         str(results["root"] / "figures"), str(tmp_path / "paper.pdf")],
        capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode != 0
    assert "scripts/setup.sh" in proc.stderr
    assert "texlive-latex-base texlive-latex-recommended latexmk lmodern" in proc.stderr
    assert not (tmp_path / "paper.pdf").exists()
