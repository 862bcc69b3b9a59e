# Ablation of the time step: the accuracy-cost study's time-step control rerun with one effect
# changed at a time (studies/config.yaml, `ablation`), several seeds per setting; which effect
# carries the time-step dependence of the headline outputs (tables ablation*.csv, Fig. 14).

wildcard_constraints:
    variant="[A-Za-z0-9_]+",


rule ablation_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/ablation/{{variant}}/{{point}}/seed{{seed}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=fidelity_case,
        sets=ablation_sets,
        scales=ablation_scales,
        what=lambda wc: f"profile {wc.profile}, ablation {wc.variant}, "
                        f"{ABLATION['control']} x{wc.point}, seed {wc.seed}",
    log:
        f"{RESULTS}/{{profile}}/ablation/{{variant}}/{{point}}/seed{{seed}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule ablation_run:
    input:
        scene=f"{RESULTS}/{{profile}}/ablation/{{variant}}/{{point}}/seed{{seed}}/scene.yaml",
        state=ablation_state,
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/ablation/{{variant}}/{{point}}/seed{{seed}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/ablation/{{variant}}/{{point}}/seed{{seed}}/run.manifest.json",
    params:
        start=start_option,
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/ablation/{{variant}}/{{point}}/seed{{seed}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} {params.start} --threads {threads} "
        "--quiet --resume > {log} 2>&1"


# ablation_runs.csv: one row per run (variant, factor, seed, headline outputs, cost);
# ablation.csv: per variant and factor the seed means and scatter, the change against the
# variant's finest setting with its standard error, and per variant the fitted limit and order.
rule ablation_table:
    input:
        ablation_runs,
    output:
        runs=f"{RESULTS}/{{profile}}/tables/ablation_runs.csv",
        table=f"{RESULTS}/{{profile}}/tables/ablation.csv",
    params:
        rows=ablation_rows,
    log:
        f"{RESULTS}/{{profile}}/tables/ablation.log",
    conda:
        "../envs/python.yaml"
    script:
        "summarise_ablation.py"


# The study's own target (the paper, hence `all`, includes it): the table and Fig. 14.
rule ablation:
    input:
        table_file(fidelity_profile(PROFILE), "ablation.csv"),
        figure_file(PROFILE, "fig14_ablation.pdf"),
