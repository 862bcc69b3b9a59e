# Stages 1-3 of one case: fill the die, compact to the case's packing, unload.

rule scene:
    output:
        scene=f"{RESULTS}/{{profile}}/case{{case}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=case_settings,
    log:
        f"{RESULTS}/{{profile}}/case{{case}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule run_case:
    input:
        scene=f"{RESULTS}/{{profile}}/case{{case}}/scene.yaml",
        solver="build/dem",
    output:
        f"{RESULTS}/{{profile}}/case{{case}}/run.h5",
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/case{{case}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output} --threads {threads} --quiet > {log} 2>&1"
