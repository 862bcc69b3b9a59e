# What the pipeline simulates. A run's scene is `scene` + `stages`, overlaid by the chosen
# profile, overlaid by the case row; studies/make_scene.py does the merge.
#
# Numbers with an exponent need a sign in it (9.0e+9, not 9.0e9): Snakemake reads this file
# as YAML 1.1, which takes 9.0e9 for a string. make_scene.py refuses such strings.

profile: smoke          # fidelity profile of the default targets; --config profile=paper
results: results        # base directory of every output; --config results=DIR

# Cases of the paper: the prescribed packing fraction at the end of die compaction.
cases:
  1: {target_packing: 0.702}
  2: {target_packing: 0.678}
  3: {target_packing: 0.649}

# Cases the default targets cover; [1, 2, 3] for the paper's full set.
cases_in_all: [1]

# Everything a profile does not override: Table 1 of the paper, SI units.
scene:
  seed: 1
  particles:
    count: 10000
    diameter_min: 25.0e-6
    diameter_max: 75.0e-6
    density: 5170.0
    youngs_modulus: 9.0e+9
    poisson_ratio: 0.29
  die:
    diameter: 1.0e-3
  contact:
    normal: hertz
    restitution: 1.0
    tangential: mindlin_deresiewicz
    friction_particle: 0.3
    friction_wall: 0.1
  gravity: 9.81
  time_step:
    fraction: 0.2
  neighbor:
    skin: 12.5e-6
  output:
    every: 200

# The stages in the order they run; keys as in the scene file's stage entries.
stages:
  fill:
    packing: 0.3
    gravity_scale: 1.0
    local_damping: 0.7
    ke_ratio: 1.0e-4
    max_time: 0.05
  compact:
    velocity: 5.0e-5
    mass_scaling: 1.0e+10
    snapshot_packings: [0.525, 0.648]   # stages A and B of Fig. 3-5
  unload:
    velocity: 5.0e-5

# Fidelity profiles. The die is kept near 6-7 mean diameters in smoke so that 300 particles
# still fill several layers; the paper checked that 20-70 diameters change the curve < 2 %.
profiles:
  smoke:
    scene:
      particles: {count: 300}
      die: {diameter: 0.35e-3}
      output: {every: 100}
    stages:
      # Strong gravity settles the bed in a few thousand steps instead of ~1e6.
      fill: {gravity_scale: 1000.0, max_time: 0.005, ke_ratio: 1.0e-3}
      compact: {velocity: 5.0e-4, mass_scaling: 1.0e+8}
      unload: {velocity: 5.0e-4}
  preview:
    scene:
      particles: {count: 2000}
      die: {diameter: 0.6e-3}
    stages:
      fill: {gravity_scale: 100.0, max_time: 0.02}
      compact: {velocity: 1.0e-4, mass_scaling: 1.0e+9}
      unload: {velocity: 1.0e-4}
  paper:
    scene:
      particles: {count: 10000}
      die: {diameter: 1.0e-3}
    stages:
      compact: {mass_scaling: 1.0e+10}
