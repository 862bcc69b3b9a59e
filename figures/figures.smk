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
