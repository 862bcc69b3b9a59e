# What the pipeline simulates. A run's scene is `scene` + `stages`, overlaid by the chosen
# profile, overlaid by the case row; studies/make_scene.py does the merge.
#
# Numbers with an exponent need a sign in it (9.0e+9, not 9.0e9): Snakemake reads this file
# as YAML 1.1, which takes 9.0e9 for a string. make_scene.py refuses such strings.

# Fidelity profile of the default targets; --config profile=smoke for the quick one. Chosen by
# the accuracy-cost study (tables/profiles.csv): the cheapest profile whose headline outputs stay
# within 5 % of the paper profile's. At their die sizes (7 and 12 mean diameters against 20) smoke
# and preview read the consolidation pressure 26 % and 11 % high and the peak strain 22 % and 19 %
# high (docs/figures/profiles.csv).
profile: paper
results: results        # base directory of every output; --config results=DIR

# Cases of the paper: the prescribed packing fraction at the end of die compaction.
cases:
  1: {target_packing: 0.702}
  2: {target_packing: 0.678}
  3: {target_packing: 0.649}

# Cases the default targets cover: the paper's full set.
cases_in_all: [1, 2, 3]

# Sweeps over bond parameters (Figs. 10, 11). Each runs its case's fill, compaction, unloading
# and relaxation once (a run that saves its end state) and every point continues that state with
# its own bonds and unconfined compression: a bond sweep never recompacts. `key` is the path of
# the scene key the sweep sets; `values` the points (their directory names: the values, %g).
sweeps:
  lambda:
    case: 1
    key: [bonds, radius_multiplier]
    values: [0.4, 0.55, 0.68, 0.85, 1.0]
  sigma_b:
    case: 1
    key: [bonds, strength]
    values: [5.0e+6, 10.0e+6, 15.0e+6, 20.0e+6, 25.0e+6]

# Sweeps the default targets cover.
sweeps_in_all: [lambda, sigma_b]

# Accuracy-cost study (Fig. 12, tables fidelity*.csv): case `case` of the chosen profile, rerun
# with one fidelity control changed at a time and everything else as the profile has it. A
# control's `keys` are scene key paths ([stages, <type>, key] for a stage key); a setting
# multiplies each by factor**power (the profile's value times the factor), so the same table
# serves every profile. `reference` is the control's most accurate setting, against which the
# errors are measured; factor 1 is the profile itself (one set of runs shared by all controls).
# Every setting runs with each of `seeds` (the scene's seed: another random fill), except the
# factors listed in `one_seed`, which run the first seed only (the costly large beds).
# `controls_in_study`: the controls the study runs (all of `controls` if absent).
# `profile`: the profile the study varies, whichever profile the targets are made for (its
# ~47 runs cost ~47 case runs of that profile: minutes for smoke, days for paper); leave it out
# to vary the chosen profile itself.
fidelity:
  profile: smoke
  case: 1
  seeds: [1, 2, 3]
  controls_in_study: [time_step, compress_time_step, mass_scaling, punch_speed, particle_count, skin,
                      fill_gravity, fill_packing]
  controls:
    time_step:
      label: "time step / critical step"
      # the relaxation is a number of steps: scaled by 1/factor, it lasts the same time
      keys: [[time_step, fraction], [stages, relax, steps], [stages, compress, time_step_fraction]]
      powers: [1, -1, 1]
      integer: [false, true, false]
      factors: [0.25, 0.5, 1.0, 2.0, 4.0]
      reference: 0.25
      limit_variable: dt_fraction        # each output's limit as it goes to 0 (fidelity.csv)
    compress_time_step:
      label: "time step of the unconfined compression / critical step"
      # the compression alone: every setting continues its seed's saved compaction
      keys: [[stages, compress, time_step_fraction]]
      factors: [0.25, 0.5, 1.0, 2.0]
      reference: 0.25
      limit_variable: compress_dt_fraction
    compact_time_step:
      label: "time step of the die compaction and unloading / critical step"
      # the compaction and unloading alone: every setting continues its seed's saved fill (a
      # stage without its own fraction has time_step.fraction, and is scaled from that)
      keys: [[stages, compact, time_step_fraction], [stages, unload, time_step_fraction]]
      factors: [0.5, 1.0, 2.0]
      reference: 0.5
      limit_variable: dt_fraction
    mass_scaling:
      label: "mass scaling of the die compaction"
      keys: [[stages, compact, mass_scaling]]   # unloading keeps it
      factors: [0.01, 0.1, 1.0, 10.0]
      reference: 0.01
      limit_variable: v_sqrt_s_m_s       # the compaction's inertial number goes as v sqrt(s)
    punch_speed:
      label: "punch speed of the unconfined compression"
      keys: [[stages, compress, velocity]]
      factors: [0.25, 0.5, 1.0, 2.0]
      reference: 0.25
      limit_variable: strain_rate_per_s  # the compression's inertial number goes as the rate
    particle_count:
      label: "die diameter (particle count ~ D^3)"
      keys: [[die, diameter], [particles, count]]
      powers: [1, 3]
      integer: [false, true]
      factors: [1.0, 1.26, 1.587, 2.0, 2.857]   # smoke: 7 mean diameters ... 20 (the paper's die)
      reference: 2.857
      one_seed: [1.587, 2.0, 2.857]
    skin:
      label: "Verlet skin"
      keys: [[neighbor, skin]]
      factors: [0.25, 0.5, 1.0, 2.0]
      reference: 2.0
    fill_gravity:
      label: "gravity of the fill / g"
      # factors of smoke's 1000 g: 1, 10, 100, 1000 g; max_time goes with the fall time, g^-1/2
      keys: [[stages, fill, gravity_scale], [stages, fill, max_time]]
      powers: [1, -0.5]
      factors: [0.001, 0.01, 0.1, 1.0]
      reference: 0.001                   # the physical gravity
      outputs: [pressure_at_stage_a_pa, pressure_at_stage_b_pa, consolidation_pressure_pa,
                strength_pa]
    fill_packing:
      label: "packing of the generated bed"
      # 0.3 and 0.36, the most the generator places (it grows the bed when crowded): a shorter fall
      keys: [[stages, fill, packing]]
      factors: [1.0, 1.2]
      reference: 1.0
      outputs: [pressure_at_stage_a_pa, pressure_at_stage_b_pa, consolidation_pressure_pa,
                strength_pa]
  # The study at the paper's scale (target `accuracy_cost_at_scale`, tables of that profile): the
  # controls of the unconfined compression on the profile itself, every setting continuing its
  # seed's saved compaction. A control here takes the study's definition above, with its own
  # `factors` and `reference` where given.
  # `post_peak_fraction` (here or in at_scale): the study's compressions stop once the stress has
  # fallen below this fraction of its peak (past 1.25 times its strain, 1 % of the bonds broken:
  # stage.compress.post_peak_*). Every output the study reads is taken at the peak, so they keep
  # their bits. Not on smoke: a 300-particle curve can rise again (docs/accuracy-cost.md).
  at_scale:
    profile: paper
    seeds: [1, 2]
    post_peak_fraction: 0.7   # 26 % fewer compression steps on case 1 (stop at strain 0.059)
    controls:
      compress_time_step: {factors: [0.5, 1.0, 2.0], reference: 0.5}
      punch_speed: {factors: [0.5, 1.0, 2.0], reference: 0.5}
      compact_time_step: {factors: [0.5, 1.0, 2.0], reference: 0.5}
      # 100 g against the profile's 10 g, seed 1 (a fill of its own: the compaction curve from
      # stage A on and the strength must stay within 5 %)
      fill_gravity: {factors: [1.0, 10.0], reference: 1.0, one_seed: [10.0]}
      # the compaction twice as fast in v sqrt(s) (inertial number 2.3e-4 -> ~4.6e-4): how far
      # the profile's own compaction speed is from quasi-static, from the slope
      mass_scaling: {factors: [1.0, 4.0], reference: 1.0}

# Ablation of the time step (Fig. 14, tables ablation*.csv): case `fidelity.case` of
# `fidelity.profile` at each factor of the fidelity control `control`, once per variant: one
# effect changed at a time. A variant maps scene key paths (dotted; stages.<type>.<key> for a
# stage key) to the values they get, null to remove a key; `paper` (no change) shares the
# accuracy-cost study's runs. `variants_in_study`: the variants run (all if absent).
ablation:
  control: time_step
  factors: [2.0, 1.0, 0.5, 0.25]
  seeds: [1, 2, 3]
  variants:
    paper: {}
    rolling_step_cap: {contact.rolling_regularisation: step_cap}
    rolling_epsd: {contact.rolling: epsd, contact.rolling_regularisation: null}
    rolling_off: {contact.rolling: "off", contact.rolling_friction: null,
                  contact.rolling_regularisation: null}
    tangential_incremental: {contact.tangential: mindlin_incremental}
    bridges_off: {capillary.model: "off", capillary.surface_tension: null,
                  capillary.liquid_content: null, capillary.contact_angle: null}
    relax_damping_half: {stages.relax.local_damping: 0.35}

# Stability map (Fig. 13, studies/stability_map.py): its own small scenes, the same for every
# profile; quick: true runs only its corner cases (tests).
stability_map:
  quick: false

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
    normal: thornton_ning           # elastic-perfectly-plastic (Thornton & Ning 1998)
    yield_pressure: 300.0e+6        # p_y
    restitution: 1.0                # thornton_ning dissipates by plasticity: no dashpot
    tangential: mindlin_deresiewicz
    friction_particle: 0.3
    friction_wall: 0.1
    rolling: constant_torque
    rolling_friction: 0.2           # mu_r
    rolling_regularisation: spring  # near rest: a rolling spring (dt-independent), not the I|w|/dt cap
  capillary:
    model: pendular                 # s_min: the solver's default (1e-3 mean radius)
    surface_tension: 0.073          # gamma [N/m]
    liquid_content: 0.05            # V_L, liquid volume / solid volume per particle
    contact_angle: 0.0
  bonds:
    model: parallel                 # Potyondy-Cundall, made after unloading and die removal
    radius_multiplier: 0.68         # lambda
    radius_reading: contact         # R_c = flattened contact radius sqrt(R* delta_max); or min_radius
    youngs_modulus: 200.0e+6        # Y_b
    stiffness_ratio: 1.0            # k_n / k_t
    strength: 15.0e+6               # sigma_b, tension and shear
    gap_tolerance: 0.0              # bond touching pairs only
  gravity: 9.81
  time_step:
    fraction: 0.2
  neighbor:
    skin: 12.5e-6
  output:
    every: 200
  checkpoint:
    every_seconds: 300            # a killed or interrupted run resumes from here when rerun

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
  relax:
    # die removed; real inertia; local damping settles the free compact before bonding
    # (undamped, its vibration left 396 of the 703 touching pairs of the smoke compact).
    steps: 10000
    remove_die: true
    local_damping: 0.7
    mass_scaling: 1.0
  bond: {}
  compress:
    # unconfined compression, no mass scaling; velocity set per profile (strain rate ~130/s)
    velocity: 0.2
    final_strain: 0.08
    mass_scaling: 1.0
    time_step_fraction: 0.2             # as time_step.fraction; its own key for the study
    snapshot_strains: [0.011, 0.0251, 0.0456, 0.0613]   # Figs. 7 and 8
  brazilian:
    # diametral compression of the bonded compact on its side (runs of their own per case, which
    # continue the case's saved compaction: studies/brazilian.smk); the platen speed of the
    # unconfined compression, over the compact's diameter instead of its height
    velocity: 0.2
    final_strain: 0.1
    post_peak_fraction: 0.5             # stop once the force has fallen to half its peak
    mass_scaling: 1.0
    time_step_fraction: 0.2

# Fidelity profiles. `threads` is the solver's OpenMP thread count of a run (not a scene key):
# a 300-particle run is no faster on 2 threads, and on a loaded 2-core machine 2 spinning threads
# ran it 40x slower than 1 thread (measured), so smoke runs single-threaded, two cases at a time.
# Why only v sqrt(s) of the die compaction matters, and the inertial numbers each profile reaches:
# docs/accuracy-cost.md ("Quasi-static die compaction").
# A profile may name `based_on: <profile>` and give only the keys it changes (null removes one):
# studies/overlays/rolling_at_scale.yaml.
profiles:
  smoke:
    # Tests and CI: the whole pipeline (3 cases, figures, table) in about a minute on 2 cores.
    # Strong gravity settles the bed in ~1e5 steps instead of ~1e6, but then outweighs the
    # liquid bridges (bridge force / weight of a mean particle ~3 instead of ~3e+3): the fill
    # is denser than a physical one would be.
    # v sqrt(s) = 1.6: I ~ 3e-3 at the target, not quite quasi-static (pressure a few % high).
    threads: 1
    scene:
      particles: {count: 300}
      die: {diameter: 0.35e-3}
      output: {every: 100}
    stages:
      fill: {gravity_scale: 1000.0, max_time: 0.005, ke_ratio: 1.0e-3}
      compact: {velocity: 5.0e-4, mass_scaling: 1.0e+7}
      unload: {velocity: 5.0e-4}
      compress: {velocity: 0.05}
      brazilian: {velocity: 0.05}
  preview:
    # v sqrt(s) = 0.63: I ~ 5e-4 at the target (extrapolated), ~1.3e+5 compaction steps.
    threads: 2
    scene:
      particles: {count: 2000}
      die: {diameter: 0.6e-3}
    stages:
      fill: {gravity_scale: 100.0, max_time: 0.02}
      compact: {velocity: 2.0e-5, mass_scaling: 1.0e+9}
      unload: {velocity: 2.0e-5}
      compress: {velocity: 0.1}
      brazilian: {velocity: 0.1}
  paper:
    # Table 1: N = 10,000, D = 1 mm (20 mean diameters), mass scaling 1e10; v sqrt(s) = 0.5.
    # Fill at 10 g: the study's cheapest gravity within 5 % of 1 g (docs/accuracy-cost.md).
    threads: 2
    scene:
      particles: {count: 10000}
      die: {diameter: 1.0e-3}
    stages:
      fill: {gravity_scale: 10.0, max_time: 0.016}
      compact: {velocity: 5.0e-6, mass_scaling: 1.0e+10}
      unload: {velocity: 5.0e-6}
