"""Builds the paper (paper/paper.tex) with latexmk/pdflatex from the results of one profile.

The source stays in paper/; pdflatex finds the generated inputs (numbers.tex, table_*.tex,
profile.tex, written by paper/make_tables.py) and the figures (fig03 ... fig11 PDFs) through
TEXINPUTS, so nothing is copied. Auxiliary files go to a build directory under the results; the
PDF is copied to the output path at the end.

Needs latexmk and pdflatex: scripts/setup.sh installs them with the Debian packages
texlive-latex-base texlive-latex-recommended latexmk lmodern (see MISSING_TEX below).

Snakemake script (rule paper: input.tex, input.generated, input.figures; output.pdf; log), or:
    /usr/bin/python3 paper/build_paper.py PAPER.tex GENERATED_DIR FIGURES_DIR OUT.pdf [BUILD_DIR]
(BUILD_DIR defaults to build/ beside OUT.pdf).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

TEX_PACKAGES = "texlive-latex-base texlive-latex-recommended latexmk lmodern"
MISSING_TEX = (
    "{tools} not found on PATH: the paper needs LaTeX. scripts/setup.sh installs it with the "
    f"Debian packages {TEX_PACKAGES} (or: apt-get install -y --no-install-recommends "
    f"{TEX_PACKAGES})."
)


def check_tools():
    missing = [t for t in ("latexmk", "pdflatex") if shutil.which(t) is None]
    if missing:
        raise SystemExit(MISSING_TEX.format(tools=" and ".join(missing)))


def build(tex, generated, figures, out_pdf, build_dir=None, log=sys.stdout):
    """Runs latexmk -pdf on `tex`; returns the output path. Raises SystemExit with the tail of
    the LaTeX log on failure."""
    check_tools()
    tex, generated, figures = (Path(p).resolve() for p in (tex, generated, figures))
    out_pdf = Path(out_pdf).resolve()
    build_dir = Path(build_dir).resolve() if build_dir else out_pdf.parent / "build"
    build_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    # The trailing separator keeps TeX's own search path after these directories.
    env["TEXINPUTS"] = os.pathsep.join([str(tex.parent), str(generated), str(figures), ""])
    # No date in the PDF's metadata from the clock: same inputs, same bytes.
    env.setdefault("SOURCE_DATE_EPOCH", "0")
    env["FORCE_SOURCE_DATE"] = "1"
    cmd = ["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error", "-file-line-error",
           f"-output-directory={build_dir}", str(tex)]
    log.write("TEXINPUTS=" + env["TEXINPUTS"] + "\n" + " ".join(cmd) + "\n")
    log.flush()
    proc = subprocess.run(cmd, cwd=build_dir, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True)
    log.write(proc.stdout)
    built = build_dir / (tex.stem + ".pdf")
    if proc.returncode != 0 or not built.is_file():
        tail = ""
        tex_log = build_dir / (tex.stem + ".log")
        if tex_log.is_file():
            lines = tex_log.read_text(errors="replace").splitlines()
            # -file-line-error writes errors as "file:line: message"; others start with "!".
            errors = [k for k, line in enumerate(lines)
                      if line.startswith("!") or re.match(r"^[^:\s]+\.\w+:\d+: ", line)]
            start = max(0, (errors[0] if errors else len(lines)) - 5)
            tail = "\n".join(lines[start:start + 30])
        raise SystemExit(
            f"latexmk failed (exit {proc.returncode}) on {tex}; log {tex_log}:\n{tail}")
    out_pdf.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_pdf.with_suffix(".pdf.tmp")
    shutil.copyfile(built, tmp)
    os.replace(tmp, out_pdf)
    log.write(f"wrote {out_pdf}\n")
    return out_pdf


def main(argv):
    if len(argv) not in (4, 5):
        sys.exit(__doc__)
    build(*argv)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        try:
            check_tools()
        except SystemExit as missing:
            log.write(f"{missing}\n")
            raise
        generated = Path(sm.input.generated[0]).parent
        figures = Path(sm.input.figures[0]).parent
        build(sm.input.tex, generated, figures, sm.output.pdf, log=log)


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
