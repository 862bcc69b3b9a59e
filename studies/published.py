"""What He et al. (2015) report: the one place in the code where a published number is typed.

Source: Y. He, Z. Wang, T.J. Evans, A.B. Yu, R.Y. Yang, "DEM study of the mechanical strength of
iron ore compacts", Int. J. Miner. Process. 142 (2015) 73-81. Where each value is in the paper is
given beside it. Everything else in the reproduced-vs-reported table (studies/summarise_reported.py)
and on the figures that mark these values (Figs. 3, 6, 7, 8) comes from the runs.

Units: SI (Pa, N), packing fractions and strains as fractions (0.04, not 4 %).
"""

CITATION = "He et al. (2015), Int. J. Miner. Process. 142:73-81"

# Table 2: die compaction, experiments in a 12.5 mm die, the simulations calibrated to them.
# The pressures are the forces over a 12.7 mm (1/2 inch) bore: 4 kN / (pi (12.7 mm)^2 / 4) =
# 31.6 MPa, whereas over the 12.5 mm die it would be 32.6 MPa. Compare pressures, not forces
# (our die is 0.35-1 mm wide).
TABLE2 = {
    "1": {"force_n": 4.0e3, "pressure_pa": 31.60e6, "packing": 0.702},
    "2": {"force_n": 3.0e3, "pressure_pa": 23.62e6, "packing": 0.678},
    "3": {"force_n": 2.0e3, "pressure_pa": 15.77e6, "packing": 0.649},
}
TABLE2_DIE_DIAMETER_M = 12.5e-3  # the experiments' die (Table 2)
TABLE2_BORE_DIAMETER_M = 12.7e-3  # the bore the table's pressures are computed with (1/2 inch)

# Stages A-D of case 1 (Figs. 3-5): mean packing at A, B and C (C: end of loading); D is the
# end of unloading, for which the paper gives no packing.
COMPACTION_STAGES = {"A": 0.525, "B": 0.648, "C": 0.702}
COMPACTION_STAGES_CASE = "1"

# Unconfined compression (Section 3.2, Fig. 6a): the stress peaks "when the axial strain reaches
# around 4 %".
PEAK_STRAIN = 0.04
# Stages A-D of Figs. 7-8 (case 1): axial strains at which the failure pattern and the broken
# bonds are shown.
FAILURE_STAGES = {"A": 0.011, "B": 0.0251, "C": 0.0456, "D": 0.0613}

# Qualitative claims (Sections 3.2-3.3, Figs. 6b, 8, 11) and the measured quantity that tests
# each (studies/summarise_reported.py):
CLAIMS = {
    "failure_mode": "the primary failure mode at all stages is shear (Fig. 8)",
    "strength_vs_pressure": "strength grows linearly with consolidation pressure (Fig. 6b)",
    "strength_vs_lambda": "strength grows non-linearly with the bond radius multiplier (Fig. 11a)",
    "strength_vs_sigma_b": "strength grows about linearly with the bond strength (Fig. 11b)",
    "peak_strain_vs_lambda": "the strain at failure is almost unchanged with lambda (Fig. 11a)",
    "die_size": "a die of 20 to 70 particle diameters changes the compaction curve by < 2 %",
}
# The die-size check of the paper (Section 2): 20 -> 70 mean diameters, < 2 % change.
DIE_SIZE_CHANGE_MAX = 0.02
DIE_SIZE_RANGE_D = (20.0, 70.0)

# The caption note of Figs. 7-8: the published stage strains.
FAILURE_STAGES_NOTE = ("A-D: the stages of He et al. (2015), Figs. 7-8, at "
                       + ", ".join(f"{100.0 * v:g}" for v in FAILURE_STAGES.values())
                       + " % strain")
