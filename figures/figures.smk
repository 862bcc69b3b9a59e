# One rule per figure; figure scripts read run outputs and never run the solver.

rule fig03:
    input:
        runs_in_all,
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig03_compaction.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig03_compaction.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig03_compaction.csv",
    params:
        cases=CASES_IN_ALL,
    log:
        f"{RESULTS}/{{profile}}/figures/fig03_compaction.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig03_compaction.py"


# Figs. 4 and 5 show case 1 only (stages A-D); run_file(...) of case 1 of the chosen profile.
rule fig04:
    input:
        run=f"{RESULTS}/{{profile}}/case1/run.h5",
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig04_density.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig04_density.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig04_density.csv",
    params:
        case="1",
    log:
        f"{RESULTS}/{{profile}}/figures/fig04_density.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig04_density.py"


rule fig05:
    input:
        run=f"{RESULTS}/{{profile}}/case1/run.h5",
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig05_forces.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig05_forces.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig05_forces.csv",
    params:
        case="1",
    log:
        f"{RESULTS}/{{profile}}/figures/fig05_forces.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig05_forces.py"


# Per-case table of the die compaction (pressures, quasi-static checks, wall times).
rule compaction_table:
    input:
        runs_in_all,
    output:
        csv=f"{RESULTS}/{{profile}}/tables/compaction.csv",
    params:
        cases=CASES_IN_ALL,
    log:
        f"{RESULTS}/{{profile}}/tables/compaction.log",
    conda:
        "../envs/python.yaml"
    script:
        "../studies/summarise_compaction.py"
