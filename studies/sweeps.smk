# Sweeps: a table in config.yaml. A sweep over bond parameters runs one compaction per case (a
# run of the stages before bonding that saves its end state), continued by every sweep point with
# its own bonds and unconfined compression; any other sweep runs every stage per point.

wildcard_constraints:
    sweep="[A-Za-z0-9_]+",
    point="[-+.0-9eE]+",


rule compacted_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/compacted/case{{case}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=case_settings,
        prefix=True,
        what=lambda wc: f"profile {wc.profile}, case {wc.case}, stages before bonding",
    log:
        f"{RESULTS}/{{profile}}/compacted/case{{case}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule compacted_state:
    input:
        scene=f"{RESULTS}/{{profile}}/compacted/case{{case}}/scene.yaml",
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/compacted/case{{case}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/compacted/case{{case}}/run.manifest.json",
        state=f"{RESULTS}/{{profile}}/compacted/case{{case}}/state.h5",
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/compacted/case{{case}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} --save-state {output.state} "
        "--threads {threads} --quiet --resume > {log} 2>&1"


rule sweep_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/sweeps/{{sweep}}/{{point}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=sweep_case,
        sets=sweep_sets,
        what=lambda wc: f"profile {wc.profile}, sweep {wc.sweep}, point {wc.point}",
    log:
        f"{RESULTS}/{{profile}}/sweeps/{{sweep}}/{{point}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule sweep_run:
    input:
        scene=f"{RESULTS}/{{profile}}/sweeps/{{sweep}}/{{point}}/scene.yaml",
        state=sweep_state,
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/sweeps/{{sweep}}/{{point}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/sweeps/{{sweep}}/{{point}}/run.manifest.json",
    params:
        start=sweep_start,
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/sweeps/{{sweep}}/{{point}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} {params.start} "
        "--threads {threads} --quiet --resume > {log} 2>&1"


# Per sweep point: the strength table's columns plus the sweep, its key and the value.
rule sweep_table:
    input:
        sweep_runs,
    output:
        csv=f"{RESULTS}/{{profile}}/tables/sweep_{{sweep}}.csv",
    params:
        sweep=lambda wc: wc.sweep,
        key=lambda wc: ".".join(SWEEPS[wc.sweep]["key"]),
        values=lambda wc: [float(v) for v in SWEEPS[wc.sweep]["values"]],
    log:
        f"{RESULTS}/{{profile}}/tables/sweep_{{sweep}}.log",
    conda:
        "../envs/python.yaml"
    script:
        "summarise_sweep.py"
