import sys

configfile: "studies/config.yaml"

# shell: rules inherit PATH, where another python3 may come first; this is the one running us.
PY = sys.executable

include: "studies/common.smk"
include: "solver/solver.smk"
include: "studies/states.smk"
include: "studies/compaction.smk"
include: "studies/sweeps.smk"
include: "studies/brazilian.smk"
include: "studies/fidelity.smk"
include: "studies/ablation.smk"
include: "figures/figures.smk"
include: "studies/reported.smk"
include: "figures/paper.smk"
include: "studies/stability.smk"


rule all:
    input:
        figure_file(PROFILE, "fig03_compaction.pdf"),
        figure_file(PROFILE, "fig04_density.pdf"),
        figure_file(PROFILE, "fig05_forces.pdf"),
        figure_file(PROFILE, "fig06_strength.pdf"),
        figure_file(PROFILE, "fig07_failure.pdf"),
        figure_file(PROFILE, "fig08_broken_bonds.pdf"),
        figure_file(PROFILE, "fig09_bond_angles.pdf"),
        figure_file(PROFILE, "fig10_sweep_curves.pdf"),
        figure_file(PROFILE, "fig11_sweep_strength.pdf"),
        figure_file(PROFILE, "fig12_accuracy_cost.pdf"),
        figure_file(PROFILE, "fig13_stability_map.pdf"),
        figure_file(PROFILE, "fig14_ablation.pdf"),
        figure_file(PROFILE, "fig15_tensile_strength.pdf"),
        f"{RESULTS}/{PROFILE}/paper/paper.pdf",
        table_file(PROFILE, "compaction.csv"),
        table_file(PROFILE, "strength.csv"),
        table_file(PROFILE, "brazilian.csv"),
        [table_file(PROFILE, f"sweep_{s}.csv") for s in SWEEPS_IN_ALL],
        table_file(fidelity_profile(PROFILE), "fidelity.csv"),
        table_file(PROFILE, "profiles.csv"),
        table_file(PROFILE, "stability_map.csv"),
        table_file(fidelity_profile(PROFILE), "ablation.csv"),


# A first look: the paper's own figures (Figs. 3-11), the Brazilian test beside Fig. 6 (Fig. 15)
# and the case, Brazilian and sweep tables, without the accuracy-cost study, the ablation and the
# stability map (their own targets below; `all` has them).
rule first_look:
    input:
        [figure_file(PROFILE, f) for f in (
            "fig03_compaction.pdf", "fig04_density.pdf", "fig05_forces.pdf", "fig06_strength.pdf",
            "fig07_failure.pdf", "fig08_broken_bonds.pdf", "fig09_bond_angles.pdf",
            "fig10_sweep_curves.pdf", "fig11_sweep_strength.pdf", "fig15_tensile_strength.pdf")],
        table_file(PROFILE, "compaction.csv"),
        table_file(PROFILE, "strength.csv"),
        table_file(PROFILE, "brazilian.csv"),
        [table_file(PROFILE, f"sweep_{s}.csv") for s in SWEEPS_IN_ALL],


rule accuracy_cost:
    input:
        table_file(fidelity_profile(PROFILE), "fidelity.csv"),
        table_file(PROFILE, "profiles.csv"),
        figure_file(PROFILE, "fig12_accuracy_cost.pdf"),


# The study's compression controls on the paper's profile itself (fidelity.at_scale): every
# setting continues its seed's saved compaction of that profile.
rule accuracy_cost_at_scale:
    input:
        [table_file(AT_SCALE_PROFILE, "fidelity.csv"),
         figure_file(AT_SCALE_PROFILE, "fig12_accuracy_cost_at_scale.pdf")] if AT_SCALE else [],


rule stability:
    input:
        table_file(PROFILE, "stability_map.csv"),
        figure_file(PROFILE, "fig13_stability_map.pdf"),
