import sys

configfile: "studies/config.yaml"

# shell: rules inherit PATH, where another python3 may come first; this is the one running us.
PY = sys.executable

include: "studies/common.smk"
include: "solver/solver.smk"
include: "studies/compaction.smk"
include: "figures/figures.smk"


rule all:
    input:
        figure_file(PROFILE, "fig03_compaction.pdf"),
        figure_file(PROFILE, "fig04_density.pdf"),
        figure_file(PROFILE, "fig05_forces.pdf"),
        table_file(PROFILE, "compaction.csv"),
