# One case: fill the die, compact to the case's packing, unload, remove the die and relax, bond,
# and crush the compact in unconfined compression. The run continues its case's saved compaction
# (studies/states.smk), which continues the shared fill: its file holds every stage all the same.

rule scene:
    output:
        scene=f"{RESULTS}/{{profile}}/case{{case}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=case_settings,
        what=lambda wc: f"profile {wc.profile}, case {wc.case}",
    log:
        f"{RESULTS}/{{profile}}/case{{case}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule run_case:
    input:
        scene=f"{RESULTS}/{{profile}}/case{{case}}/scene.yaml",
        state=case_state,
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/case{{case}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/case{{case}}/run.manifest.json",
    params:
        start=start_option,
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/case{{case}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        # --resume: a job interrupted after a checkpoint (scene key checkpoint.every_seconds)
        # continues from it when rerun; the checkpoint is not an output, so Snakemake keeps it.
        "{input.solver} run {input.scene} -o {output.run} {params.start} --threads {threads} "
        "--quiet --resume > {log} 2>&1"
