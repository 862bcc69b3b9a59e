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


# Per-case table of the unconfined compression (strength, peak strain, broken bonds).
rule strength_table:
    input:
        runs_in_all,
    output:
        csv=f"{RESULTS}/{{profile}}/tables/strength.csv",
    params:
        cases=CASES_IN_ALL,
    log:
        f"{RESULTS}/{{profile}}/tables/strength.log",
    conda:
        "../envs/python.yaml"
    script:
        "../studies/summarise_strength.py"


rule fig06:
    input:
        runs_in_all,
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig06_strength.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig06_strength.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig06_strength.csv",
    params:
        cases=CASES_IN_ALL,
    log:
        f"{RESULTS}/{{profile}}/figures/fig06_strength.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig06_strength.py"


# Fig. 15, beside Fig. 6b: the Brazilian test of every case against its unconfined strength.
rule fig15:
    input:
        brazilian=brazilian_runs_in_all,
        compress=runs_in_all,
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig15_tensile_strength.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig15_tensile_strength.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig15_tensile_strength.csv",
    params:
        cases=CASES_IN_ALL,
    log:
        f"{RESULTS}/{{profile}}/figures/fig15_tensile_strength.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig15_tensile_strength.py"


# Figs. 7-9 show case 1 only, at the snapshot strains of its compress stage.
rule fig07:
    input:
        run=f"{RESULTS}/{{profile}}/case1/run.h5",
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig07_failure.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig07_failure.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig07_failure.csv",
    params:
        case="1",
    log:
        f"{RESULTS}/{{profile}}/figures/fig07_failure.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig07_failure.py"


rule fig08:
    input:
        run=f"{RESULTS}/{{profile}}/case1/run.h5",
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig08_broken_bonds.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig08_broken_bonds.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig08_broken_bonds.csv",
    params:
        case="1",
    log:
        f"{RESULTS}/{{profile}}/figures/fig08_broken_bonds.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig08_broken_bonds.py"


rule fig09:
    input:
        run=f"{RESULTS}/{{profile}}/case1/run.h5",
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig09_bond_angles.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig09_bond_angles.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig09_bond_angles.csv",
    params:
        case="1",
    log:
        f"{RESULTS}/{{profile}}/figures/fig09_bond_angles.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig09_bond_angles.py"


# Fig. 12: the accuracy-cost study (studies/fidelity.smk), error against wall time per control.
rule fig12:
    input:
        errors=lambda wc: table_file(fidelity_profile(wc.profile), "fidelity.csv"),
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost.csv",
    log:
        f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig12_accuracy_cost.py"


# Fig. 12 of the study at scale (fidelity.at_scale): the same figure from that profile's own table.
rule fig12_at_scale:
    input:
        errors=f"{RESULTS}/{{profile}}/tables/fidelity.csv",
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost_at_scale.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost_at_scale.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost_at_scale.csv",
    log:
        f"{RESULTS}/{{profile}}/figures/fig12_accuracy_cost_at_scale.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig12_accuracy_cost.py"


# Fig. 14: each headline output against the time-step fraction, one line per variant (the
# ablation of the profile the accuracy-cost study varies).
rule fig14:
    input:
        table=lambda wc: table_file(fidelity_profile(wc.profile), "ablation.csv"),
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig14_ablation.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig14_ablation.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig14_ablation.csv",
    log:
        f"{RESULTS}/{{profile}}/figures/fig14_ablation.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig14_ablation.py"
