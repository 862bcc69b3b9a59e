# Figs. 10 and 11 (the bond sweeps of case 1) and the paper built from every figure and table.

# Every figure the paper shows, in its order; each rule writes <name>.pdf, .png and .csv.
PAPER_FIGURES = [
    "fig03_compaction",
    "fig04_density",
    "fig05_forces",
    "fig06_strength",
    "fig07_failure",
    "fig08_broken_bonds",
    "fig09_bond_angles",
    "fig10_sweep_curves",
    "fig11_sweep_strength",
    "fig12_accuracy_cost",
    "fig13_stability_map",
    "fig14_ablation",
    "fig15_tensile_strength",
]
# The LaTeX inputs paper/make_tables.py writes from the runs (paper/make_tables.py GENERATED).
PAPER_GENERATED = [
    "numbers.tex",
    "table_cases.tex",
    "table_sweeps.tex",
    "table_runtimes.tex",
    "table_params.tex",
    "profile.tex",
    "table_accuracy.tex",
    "fidelity_numbers.tex",
    "table_profiles.tex",
    "table_fill.tex",
    "table_at_scale.tex",
    "table_reported.tex",
    "reported_numbers.tex",
    "table_ablation.tex",
    "ablation_numbers.tex",
]


# Fig. 10: stress-strain curves of the points of the sweeps `lambda` and `sigma_b` (config).
rule fig10:
    input:
        lam=lambda wc: sweep_run_files(wc.profile, "lambda"),
        sigma_b=lambda wc: sweep_run_files(wc.profile, "sigma_b"),
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig10_sweep_curves.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig10_sweep_curves.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig10_sweep_curves.csv",
    params:
        lam_key=lambda wc: ".".join(SWEEPS["lambda"]["key"]),
        sigma_b_key=lambda wc: ".".join(SWEEPS["sigma_b"]["key"]),
    log:
        f"{RESULTS}/{{profile}}/figures/fig10_sweep_curves.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig10_sweep_curves.py"


# Fig. 11: compressive strength and peak strain against lambda and sigma_b.
rule fig11:
    input:
        lam=lambda wc: sweep_run_files(wc.profile, "lambda"),
        sigma_b=lambda wc: sweep_run_files(wc.profile, "sigma_b"),
    output:
        pdf=f"{RESULTS}/{{profile}}/figures/fig11_sweep_strength.pdf",
        png=f"{RESULTS}/{{profile}}/figures/fig11_sweep_strength.png",
        csv=f"{RESULTS}/{{profile}}/figures/fig11_sweep_strength.csv",
    params:
        lam_key=lambda wc: ".".join(SWEEPS["lambda"]["key"]),
        sigma_b_key=lambda wc: ".".join(SWEEPS["sigma_b"]["key"]),
    log:
        f"{RESULTS}/{{profile}}/figures/fig11_sweep_strength.log",
    conda:
        "../envs/python.yaml"
    script:
        "fig11_sweep_strength.py"


# The paper's generated inputs: numbers (macros) and tables, from the case runs, the runs of
# every sweep in `sweeps_in_all` and the manifests beside them (run times). The manifests of the
# runs that saved the states they continue are inputs too: their stages' times are shown once.
rule paper_tables:
    input:
        unpack(
            lambda wc: {
                "cases": runs_in_all(wc),
                "manifests": [
                    f.replace("run.h5", "run.manifest.json")
                    for f in runs_in_all(wc) + all_sweep_runs(wc)
                ],
                "states": state_manifests(wc),
                **{f"sweep_{s}": sweep_run_files(wc.profile, s) for s in SWEEPS_IN_ALL},
            }
        ),
    output:
        numbers=f"{RESULTS}/{{profile}}/paper/generated/numbers.tex",
        table_cases=f"{RESULTS}/{{profile}}/paper/generated/table_cases.tex",
        table_sweeps=f"{RESULTS}/{{profile}}/paper/generated/table_sweeps.tex",
        table_runtimes=f"{RESULTS}/{{profile}}/paper/generated/table_runtimes.tex",
        table_params=f"{RESULTS}/{{profile}}/paper/generated/table_params.tex",
        profile_tex=f"{RESULTS}/{{profile}}/paper/generated/profile.tex",
    params:
        profile=lambda wc: wc.profile,
        sweeps=[(s, ".".join(SWEEPS[s]["key"])) for s in SWEEPS_IN_ALL],
        # The reference set-up the profile's fidelity is set against: the first case in the
        # profile `paper` (Table 1 of the paper: N, D, mass scaling; its punch speeds).
        reference={
            "name": "paper",
            "base": {"scene": config["scene"], "stages": config["stages"]},
            "profile": config["profiles"].get("paper", {}),
            "case": CASES[CASES_IN_ALL[0]],
        },
    log:
        f"{RESULTS}/{{profile}}/paper/generated/make_tables.log",
    conda:
        "../envs/python.yaml"
    script:
        "../paper/make_tables.py"


# The accuracy-cost table and the numbers of the study and of the stability map.
rule paper_fidelity_tables:
    input:
        unpack(lambda wc: {
            "errors": table_file(fidelity_profile(wc.profile), "fidelity.csv"),
            "stability": f"{RESULTS}/{wc.profile}/tables/stability_map.csv",
            "profiles": f"{RESULTS}/{wc.profile}/tables/profiles.csv",
            # the study at scale is in the paper of its own profile only
            **({"at_scale": table_file(wc.profile, "fidelity.csv")} if at_scale(wc.profile)
               else {}),
        }),
    output:
        table=f"{RESULTS}/{{profile}}/paper/generated/table_accuracy.tex",
        numbers=f"{RESULTS}/{{profile}}/paper/generated/fidelity_numbers.tex",
        profiles=f"{RESULTS}/{{profile}}/paper/generated/table_profiles.tex",
        fill=f"{RESULTS}/{{profile}}/paper/generated/table_fill.tex",
        at_scale=f"{RESULTS}/{{profile}}/paper/generated/table_at_scale.tex",
    params:
        case=str(FIDELITY.get("case", 1)),
        study_profile=lambda wc: fidelity_profile(wc.profile),
        at_scale_profile=lambda wc: wc.profile,
        at_scale_post_peak=lambda wc: study_post_peak(wc.profile),
    log:
        f"{RESULTS}/{{profile}}/paper/generated/make_fidelity_tables.log",
    conda:
        "../envs/python.yaml"
    script:
        "../paper/make_fidelity_tables.py"


# The time-step ablation's table and numbers, from the study's profile's tables/ablation.csv.
rule paper_ablation_table:
    input:
        table=lambda wc: table_file(fidelity_profile(wc.profile), "ablation.csv"),
    output:
        table=f"{RESULTS}/{{profile}}/paper/generated/table_ablation.tex",
        numbers=f"{RESULTS}/{{profile}}/paper/generated/ablation_numbers.tex",
    log:
        f"{RESULTS}/{{profile}}/paper/generated/make_ablation_table.log",
    conda:
        "../envs/python.yaml"
    script:
        "../paper/make_ablation_table.py"


# The reproduced-vs-reported table and its numbers, from tables/reported.csv (rule reported_table,
# studies/reported.smk), and the rolling law's committed reading at the paper's scale
# (docs/figures/rolling_at_scale.csv: studies/overlays/rolling_at_scale.yaml's runs).
rule paper_reported_table:
    input:
        reported=f"{RESULTS}/{{profile}}/tables/reported.csv",
        rolling="docs/figures/rolling_at_scale.csv",
    output:
        table=f"{RESULTS}/{{profile}}/paper/generated/table_reported.tex",
        numbers=f"{RESULTS}/{{profile}}/paper/generated/reported_numbers.tex",
    log:
        f"{RESULTS}/{{profile}}/paper/generated/make_reported_table.log",
    conda:
        "../envs/python.yaml"
    script:
        "../paper/make_reported_table.py"


# The paper: paper/paper.tex built by latexmk/pdflatex with the generated inputs and the figures
# on TEXINPUTS (nothing copied); aux files in paper/build/ under the results. Needs LaTeX from
# the system (scripts/setup.sh), also with --use-conda.
rule paper:
    input:
        tex="paper/paper.tex",
        generated=[f"{RESULTS}/{{profile}}/paper/generated/{n}" for n in PAPER_GENERATED],
        figures=[f"{RESULTS}/{{profile}}/figures/{n}.pdf" for n in PAPER_FIGURES],
    output:
        pdf=f"{RESULTS}/{{profile}}/paper/paper.pdf",
    log:
        f"{RESULTS}/{{profile}}/paper/paper.log",
    conda:
        "../envs/python.yaml"
    script:
        "../paper/build_paper.py"
