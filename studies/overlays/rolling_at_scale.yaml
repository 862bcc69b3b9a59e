# The rolling law's reading at the paper's scale: the `paper` profile's fill and compaction with
# rolling resistance off, and with the EPSD rolling law instead of the constant torque, as the
# ablation of the time step (`ablation.variants`) sets them on the smoke scene. Each profile makes
# its own fill (the solver refuses a saved state whose physics differ). Measured, and why:
# docs/accuracy-cost.md ("The rolling law at the paper's scale"). Run, for cases 1 and 3 (seed 1):
#   snakemake -j2 --configfile studies/config.yaml studies/overlays/rolling_at_scale.yaml \
#     --set-threads compacted_state=1 fill_state=1 -- \
#     results/paper_rolling_{off,epsd}/compacted/case{1,3}/seed1/run.h5
#   /usr/bin/python3 studies/summarise_compaction.py OUT.csv results/paper_rolling_off/compacted/case*/seed1/run.h5
profiles:
  paper_rolling_off:
    based_on: paper
    scene:
      contact: {rolling: "off", rolling_friction: null, rolling_regularisation: null}
  paper_rolling_epsd:
    based_on: paper
    scene:
      contact: {rolling: epsd, rolling_regularisation: null}
