# Saved states that later runs continue (--start-from; studies/common.smk, state_chain): the fill
# of a profile and seed (run once, whatever case or setting continues it), the compaction of a
# case and seed (saved at its target_packing before the stage ends, --save-state-open: the case
# with the next higher target compacts on from it, compaction_before), and the stages before
# bonding of a case and seed (its unloading and relaxation from that compaction; every bond sweep
# point and the case's own run continue it).

rule fill_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/fill/seed{{seed}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=first_case,
        prefix="fill",
        sets=seed_sets,
        what=lambda wc: f"profile {wc.profile}, the fill of seed {wc.seed}",
    log:
        f"{RESULTS}/{{profile}}/fill/seed{{seed}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule fill_state:
    input:
        scene=f"{RESULTS}/{{profile}}/fill/seed{{seed}}/scene.yaml",
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/fill/seed{{seed}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/fill/seed{{seed}}/run.manifest.json",
        state=f"{RESULTS}/{{profile}}/fill/seed{{seed}}/state.h5",
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/fill/seed{{seed}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} --save-state {output.state} "
        "--threads {threads} --quiet --resume > {log} 2>&1"


rule compaction_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=case_settings,
        prefix="compact",
        sets=seed_sets,
        what=lambda wc: f"profile {wc.profile}, case {wc.case}, seed {wc.seed}, up to the compaction",
    log:
        f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule compaction_state:
    input:
        scene=f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/scene.yaml",
        state=compaction_start,
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/run.manifest.json",
        state=f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/state.h5",
    params:
        start=start_option,
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/compaction/case{{case}}/seed{{seed}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} {params.start} "
        "--save-state {output.state} --save-state-open --threads {threads} --quiet --resume "
        "> {log} 2>&1"


rule compacted_scene:
    output:
        scene=f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/scene.yaml",
    params:
        base=scene_base,
        profile=profile_settings,
        case=case_settings,
        prefix=True,
        sets=seed_sets,
        what=lambda wc: f"profile {wc.profile}, case {wc.case}, seed {wc.seed}, stages before bonding",
    log:
        f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/scene.log",
    conda:
        "../envs/python.yaml"
    script:
        "make_scene.py"


rule compacted_state:
    input:
        scene=f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/scene.yaml",
        state=compacted_start,
        solver="build/dem",
    output:
        run=f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/run.h5",
        manifest=f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/run.manifest.json",
        state=f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/state.h5",
    params:
        start=start_option,
    threads: run_threads
    log:
        f"{RESULTS}/{{profile}}/compacted/case{{case}}/seed{{seed}}/run.log",
    conda:
        "../envs/build.yaml"
    shell:
        "{input.solver} run {input.scene} -o {output.run} {params.start} "
        "--save-state {output.state} --threads {threads} --quiet --resume > {log} 2>&1"
