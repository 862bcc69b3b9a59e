# Sweeps: a table in config.yaml. A sweep point continues the latest saved state its key leaves
# alone (studies/states.smk): a sweep over bond parameters or the unconfined compression continues
# its case's compaction, so it never recompacts; one over a later stage of the die compaction
# continues the shared fill; one over the particles or the physics runs every stage per point.

wildcard_constraints:
    sweep="[A-Za-z0-9_]+",
    point="[-+.0-9eE]+",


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
        start=start_option,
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
