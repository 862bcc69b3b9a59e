# Accuracy-cost study: case `fidelity.case` of the profile rerun with one fidelity control scaled
# at a time (studies/config.yaml, `fidelity`), several seeds per setting; a table of every run,
# one of the errors against each control's reference setting, and Fig. 12. A setting continues
# the fill or compaction of its seed that its control leaves alone (studies/states.smk); its cost
# (CPU time) counts the runs it continues.

wildcard_constraints:
    control="[A-Za-z0-9_]+",


rule fidelity_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/fidelity/{{control}}/{{point}}/seed{{seed}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=fidelity_case,
        sets=fidelity_sets,
        scales=fidelity_scales,
        what=lambda wc: f"profile {wc.profile}, fidelity {wc.control} x{wc.point}, seed {wc.seed}",
    log:
        f"{RESULTS}/{{profile}}/fidelity/{{control}}/{{point}}/seed{{seed}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule fidelity_run:
    input:
        scene=f"{RESULTS}/{{profile}}/fidelity/{{control}}/{{point}}/seed{{seed}}/scene.yaml",
        state=fidelity_state,
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/fidelity/{{control}}/{{point}}/seed{{seed}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/fidelity/{{control}}/{{point}}/seed{{seed}}/run.manifest.json",
    params:
        start=start_option,
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/fidelity/{{control}}/{{point}}/seed{{seed}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} {params.start} --threads {threads} "
        "--quiet --resume > {log} 2>&1"


# fidelity_runs.csv: one row per run (control, factor, seed, headline outputs, cost);
# fidelity.csv: per control and factor the seed mean, scatter and error against the reference.
rule fidelity_table:
    input:
        fidelity_runs,
    output:
        runs=f"{RESULTS}/{{profile}}/tables/fidelity_runs.csv",
        errors=f"{RESULTS}/{{profile}}/tables/fidelity.csv",
    params:
        rows=fidelity_rows,
    log:
        f"{RESULTS}/{{profile}}/tables/fidelity.log",
    conda:
        "../envs/python.yaml"
    script:
        "summarise_fidelity.py"


# Every profile placed on the study's control axes, with the study's errors there (is it within
# 5 % of the converged result?): studies/summarise_profiles.py.
rule profile_table:
    input:
        errors=lambda wc: table_file(fidelity_profile(wc.profile), "fidelity.csv"),
    output:
        csv=f"{RESULTS}/{{profile}}/tables/profiles.csv",
    log:
        f"{RESULTS}/{{profile}}/tables/profiles.log",
    conda:
        "../envs/python.yaml"
    script:
        "summarise_profiles.py"
