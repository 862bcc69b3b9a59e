# The solver's stability map: time-step fraction against bond/particle stiffness contrast and
# against overlap depth, with its own small scenes (the profile's particle counts do not enter;
# the profile stays in the paths like every other target). The script fails when a run the
# solver accepts (fraction <= 1, no override) stops or finishes without passing its checks.

rule stability_map:
    input:
        solver="build/dem",
    output:
        csv=table_file("{profile}", "stability_map.csv"),
    params:
        quick=bool((config.get("stability_map") or {}).get("quick", False)),
    threads: 2
    log:
        table_file("{profile}", "stability_map.log"),
    conda:
        "../envs/python.yaml"
    script:
        "stability_map.py"


rule fig13:
    input:
        csv=table_file("{profile}", "stability_map.csv"),
    output:
        pdf=figure_file("{profile}", "fig13_stability_map.pdf"),
        png=figure_file("{profile}", "fig13_stability_map.png"),
        csv=figure_file("{profile}", "fig13_stability_map.csv"),
    log:
        figure_file("{profile}", "fig13_stability_map.log"),
    conda:
        "../envs/python.yaml"
    script:
        "../figures/fig13_stability_map.py"
