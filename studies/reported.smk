# Reproduced vs reported (tables/reported.csv, the paper's Table "reproduced vs reported") and the
# reference a rerun is checked against (docs/reference/<profile>/, scripts/compare_reference.py).


# Every published value and claim of He et al. (2015) against the runs (studies/published.py
# holds the published values). The seed scatter is an accuracy-cost table's (fidelity.csv of
# reported_scatter_profile): the cases and sweeps run one seed each.
rule reported_table:
    input:
        compaction=f"{RESULTS}/{{profile}}/tables/compaction.csv",
        strength=f"{RESULTS}/{{profile}}/tables/strength.csv",
        sweeps=lambda wc: [table_file(wc.profile, f"sweep_{s}.csv") for s in SWEEPS_IN_ALL],
        stages=f"{RESULTS}/{{profile}}/figures/fig03_compaction.csv",
        failure=f"{RESULTS}/{{profile}}/figures/fig08_broken_bonds.csv",
        scatter=lambda wc: table_file(reported_scatter_profile(wc.profile), "fidelity.csv"),
    output:
        csv=f"{RESULTS}/{{profile}}/tables/reported.csv",
    params:
        scatter_profile=lambda wc: reported_scatter_profile(wc.profile),
    log:
        f"{RESULTS}/{{profile}}/tables/reported.log",
    conda:
        "../envs/python.yaml"
    script:
        "summarise_reported.py"


REFERENCE_FIGURES = ["fig03_compaction", "fig06_strength", "fig10_sweep_curves",
                     "fig11_sweep_strength"]


# The reference of a profile: its case and sweep tables and a provenance file, written into the
# repository (docs/reference/<profile>/). Regenerate it with
#     snakemake -j2 reference --forcerun reference_tables --config profile=smoke results=results/reference-run
# (--forcerun: the committed files may look newer than a fresh run's tables).
rule reference_tables:
    input:
        tables=[f"{RESULTS}/{{profile}}/tables/compaction.csv",
                f"{RESULTS}/{{profile}}/tables/strength.csv"]
        + [f"{RESULTS}/{{profile}}/tables/sweep_{s}.csv" for s in SWEEPS_IN_ALL],
        # PNG previews of the figures of the cases and sweeps (the README shows them)
        figures=[f"{RESULTS}/{{profile}}/figures/{n}.png" for n in REFERENCE_FIGURES],
    output:
        tables=["docs/reference/{profile}/tables/compaction.csv",
                "docs/reference/{profile}/tables/strength.csv"]
        + [f"docs/reference/{{profile}}/tables/sweep_{s}.csv" for s in SWEEPS_IN_ALL],
        figures=[f"docs/reference/{{profile}}/figures/{n}.png" for n in REFERENCE_FIGURES],
        provenance="docs/reference/{profile}/provenance.json",
    params:
        profile=lambda wc: wc.profile,
    log:
        f"{RESULTS}/{{profile}}/reference.log",
    conda:
        "../envs/python.yaml"
    script:
        "../scripts/write_reference.py"


# The reference of the chosen profile (--config profile=NAME).
rule reference:
    input:
        f"docs/reference/{PROFILE}/provenance.json",
