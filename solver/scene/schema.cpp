#include "scene/schema.hpp"

#include <fmt/format.h>

namespace dem {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec num(std::string sec, std::string key, std::string unit, std::string def, double lo,
            double hi, bool lo_open, bool hi_open, std::string doc) {
  KeySpec s{std::move(sec), std::move(key), KeyType::Number, std::move(unit), std::move(def)};
  s.lo = lo;
  s.hi = hi;
  s.lo_open = lo_open;
  s.hi_open = hi_open;
  s.doc = std::move(doc);
  return s;
}
KeySpec integer(std::string sec, std::string key, std::string def, double lo, double hi,
                std::string doc) {
  KeySpec s{std::move(sec), std::move(key), KeyType::Integer, "-", std::move(def)};
  s.lo = lo;
  s.hi = hi;
  s.doc = std::move(doc);
  return s;
}
KeySpec choice(std::string sec, std::string key, std::string def, std::vector<std::string> ch,
               std::string doc) {
  KeySpec s{std::move(sec), std::move(key), KeyType::Choice, "-", std::move(def)};
  s.choices = std::move(ch);
  s.doc = std::move(doc);
  return s;
}
KeySpec optional(KeySpec s) {
  s.optional = true;
  return s;
}

std::vector<KeySpec> build() {
  std::vector<KeySpec> v;
  // top level
  v.push_back(integer("", "seed", "1", 0, 4294967295.0,
                      "Random seed of the particle generation; `--seed` overrides it."));
  v.push_back(num("", "gravity", "m/s^2", "9.81", 0, 1e4, false, false,
                  "Gravitational acceleration along -z; weight is m g with the physical mass."));
  // particles
  v.push_back(integer("particles", "count", "", 1, 5e6,
                      "Number of particles N (ignored with `from_file`)."));
  v.push_back(num("particles", "diameter_min", "m", "", 0, kInf, true, false,
                  "Smallest diameter of the uniform size distribution."));
  v.push_back(num("particles", "diameter_max", "m", "", 0, kInf, true, false,
                  "Largest diameter of the uniform size distribution (>= diameter_min)."));
  v.push_back(num("particles", "density", "kg/m^3", "", 0, 1e5, true, false, "Solid density rho."));
  v.push_back(num("particles", "youngs_modulus", "Pa", "", 0, 1e13, true, false,
                  "Young's modulus Y of the particle material."));
  v.push_back(num("particles", "poisson_ratio", "-", "", -1, 0.5, true, true, "Poisson ratio nu."));
  v.push_back(optional(KeySpec{"particles", "from_file", KeyType::String, "-", "", 0, 0, false,
                               false, {},
                               "Text file of `id x y z d` lines (metres) to start from instead of "
                               "a fill stage; relative to the scene file."}));
  // die
  v.push_back(num("die", "diameter", "m", "", 0, kInf, true, false,
                  "Inner diameter D of the cylindrical die (> 2 diameter_max)."));
  v.push_back(optional(num("die", "lid_z", "m", "", 0, kInf, true, false,
                           "Initial height of the upper punch with `from_file`; default: just "
                           "above the highest particle.")));
  // walls
  v.push_back(optional(num("walls", "youngs_modulus", "Pa", "", 0, 1e13, true, false,
                           "Young's modulus of punches and die; default: the particles'.")));
  v.push_back(optional(num("walls", "poisson_ratio", "-", "", -1, 0.5, true, true,
                           "Poisson ratio of punches and die; default: the particles'.")));
  {
    KeySpec s{"walls", "rigid", KeyType::Bool, "-", "false"};
    s.doc = "Elastically rigid walls: E* = Y/(1-nu^2) and G* = G/(2-nu) of the particle alone.";
    v.push_back(s);
  }
  // contact
  v.push_back(choice("contact", "normal", "hertz", {"hertz", "thornton_ning"},
                     "Normal contact law: elastic Hertz, or the elastic-perfectly-plastic law of "
                     "Thornton & Ning (1998)."));
  v.push_back(optional(num("contact", "yield_pressure", "Pa", "", 0, 1e12, true, false,
                           "Limiting contact pressure p_y of thornton_ning (required there, "
                           "refused with hertz).")));
  v.push_back(choice("contact", "tangential", "mindlin_deresiewicz",
                     {"mindlin_deresiewicz", "mindlin_incremental", "off"},
                     "Tangential law: the paper's Mindlin-Deresiewicz form from the stored "
                     "displacement, its incremental form, or none (frictionless)."));
  v.push_back(num("contact", "restitution", "-", "1.0", 0, 1, true, false,
                  "Coefficient of restitution of the Hertz dashpot (Tsuji form); 1 = elastic. "
                  "thornton_ning dissipates by plasticity and takes no dashpot (must be 1)."));
  v.push_back(choice("contact", "rolling", "off", {"off", "constant_torque", "epsd"},
                     "Rolling resistance: the paper's constant torque -mu_r R |F_n| w/|w| "
                     "(regularised near rest, contact.rolling_regularisation), or the EPSD "
                     "spring-slider of Ai et al. (2011)."));
  v.push_back(choice("contact", "rolling_regularisation", "spring", {"spring", "step_cap"},
                     "constant_torque near rest: a rolling spring per contact side that reaches "
                     "the paper's torque after a small rotation (stiffness kappa (2 E* a) mu_r^2 "
                     "R^2, independent of the time step), or the cap I|w|/dt per particle (a "
                     "damper I/dt at rest: it stiffens as dt shrinks; for ablations)."));
  v.push_back(num("contact", "rolling_stiffness", "-", "2.25", 0, 1e6, true, false,
                  "Rolling spring factor kappa of the spring regularisation and of epsd: "
                  "k_r = kappa (2 E* a) mu_r^2 R^2 (Ai et al. 2011: 2.25)."));
  v.push_back(optional(num("contact", "rolling_friction", "-", "", 0, 10, false, false,
                           "Rolling friction coefficient mu_r (required when rolling is on; "
                           "the paper: 0.2).")));
  v.push_back(num("contact", "friction_particle", "-", "0.3", 0, 10, false, false,
                  "Sliding friction mu_s, particle-particle."));
  v.push_back(num("contact", "friction_wall", "-", "0.1", 0, 10, false, false,
                  "Sliding friction mu_s, particle-wall."));
  // capillary bridges
  v.push_back(choice("capillary", "model", "off", {"off", "pendular"},
                     "Pendular liquid bridges between particles and with walls; the neighbour "
                     "search reaches the rupture distance only when on."));
  v.push_back(num("capillary", "surface_tension", "N/m", "0.073", 0, 10, true, false,
                  "Liquid surface tension gamma."));
  v.push_back(num("capillary", "contact_angle", "rad", "0", 0, 1.5, false, false,
                  "Contact angle theta_c."));
  v.push_back(num("capillary", "liquid_content", "-", "0.05", 0, 0.5, true, false,
                  "Liquid volume per particle as a fraction of its solid volume (phi)."));
  v.push_back(optional(num("capillary", "s_min", "m", "", 0, kInf, true, false,
                           "Smallest gap in the bridge force (roughness); default 1e-3 of the "
                           "mean particle radius.")));
  v.push_back(choice("capillary", "wall_form", "paper", {"paper", "exact"},
                     "Particle-wall bridge: the paper's small-gap form or the exact "
                     "sphere-plate form."));
  // parallel bonds
  v.push_back(choice("bonds", "model", "off", {"off", "parallel"},
                     "Potyondy-Cundall parallel bonds, made by a `bond` stage between touching "
                     "particles; no bond state exists when off."));
  v.push_back(num("bonds", "radius_multiplier", "-", "0.68", 0, 10, true, false,
                  "lambda: bond radius R_b = lambda R_c."));
  v.push_back(choice("bonds", "radius_reading", "contact", {"contact", "min_radius"},
                     "R_c: the radius of the flattened contact left by the compaction, "
                     "sqrt(R* delta_max) (a pair needs a contact to be bonded), or min(R_i, R_j) "
                     "(Potyondy & Cundall)."));
  v.push_back(num("bonds", "youngs_modulus", "Pa", "200e6", 0, 1e13, true, false,
                  "Y_b: bond normal stiffness per unit area k_n = Y_b / L_0, L_0 the centre "
                  "distance when the bond forms."));
  v.push_back(num("bonds", "stiffness_ratio", "-", "1.0", 0, 1e3, true, false,
                  "psi = k_n / k_t."));
  v.push_back(num("bonds", "strength", "Pa", "15e6", 0, 1e12, true, false,
                  "sigma_b: tensile and shear strength; tension breaks at -F_n/A + |M_b| R_b/I "
                  ">= sigma_b, shear at |F_s|/A + |M_t| R_b/J >= sigma_b."));
  v.push_back(num("bonds", "gap_tolerance", "m", "0", 0, kInf, false, false,
                  "Pairs with a surface gap <= this are bonded (0 = touching only); must be "
                  "below the neighbour skin."));
  // time step
  v.push_back(num("time_step", "fraction", "-", "0.2", 0, 1, true, false,
                  "Time step as a fraction of the critical step min(Rayleigh step of the "
                  "smallest particle, sqrt(m/k) of the stiffest interaction), with mass scaling."));
  v.push_back(num("time_step", "max_overlap_ratio", "-", "0.05", 0, 0.5, true, false,
                  "Overlap delta/R* at which the stiffest contact stiffness 2E*a is evaluated "
                  "for the critical step."));
  {
    KeySpec s{"time_step", "unsafe_override", KeyType::Bool, "-", "false"};
    s.doc = "Accept a fraction above 1 (a step above the stable limit), for stability studies; "
            "a run that then blows up stops with a diagnostic once a particle moves more than "
            "0.2 of its radius in a step. Not caught: bonds the too-large step breaks before "
            "that (bond-limited steps from 1.5 x dt_crit, Fig. 13).";
    v.push_back(s);
  }
  // neighbour search
  v.push_back(num("neighbor", "skin", "m", "", 0, kInf, true, false,
                  "Verlet skin; default 0.25 diameter_min. The list is rebuilt when a particle "
                  "has moved skin/2."));
  v.back().optional = true;
  // output
  v.push_back(integer("output", "every", "200", 1, 1e9,
                      "Time-series sample interval [steps]; every stage end is sampled too."));
  {
    KeySpec s{"output", "progress_seconds", KeyType::Number, "s", "0.5"};
    s.lo = 0.01;
    s.doc = "Wall-time interval of the progress line on a terminal.";
    v.push_back(s);
  }
  // checkpoints
  v.push_back(integer("checkpoint", "every_steps", "0", 0, 1e12,
                      "Write a checkpoint every this many steps (0 = not by steps); `dem run "
                      "--resume` continues from it to the same bits."));
  v.push_back(num("checkpoint", "every_seconds", "s", "0", 0, kInf, false, false,
                  "Write a checkpoint every this many seconds of wall time (0 = not by time)."));
  // stages
  v.push_back(choice("stage", "type", "",
                     {"fill", "compact", "unload", "hold", "relax", "bond", "compress", "brazilian"},
                     "Stage kind; stages run in the listed order."));
  v.push_back(optional(KeySpec{"stage", "name", KeyType::String, "-", "", 0, 0, false, false, {},
                               "Group name in the output; default: the type."}));
  v.push_back(num("stage.fill", "packing", "-", "0.3", 0.01, 0.5, false, false,
                  "Packing fraction of the random non-overlapping generation (loose)."));
  v.push_back(num("stage.fill", "gravity_scale", "-", "1", 0, 1e6, true, false,
                  "Factor on gravity while settling (accelerates the fall; 1 = physical)."));
  v.push_back(num("stage.fill", "local_damping", "-", "0.7", 0, 1, false, true,
                  "Cundall local damping factor while settling: F_k - alpha |F_k| sign(v_k)."));
  v.push_back(num("stage.fill", "ke_ratio", "-", "1e-4", 0, 1, true, false,
                  "Settled when the kinetic energy < ke_ratio N m_mean g d_mean (checked after "
                  "the free-fall time of the generated bed)."));
  v.push_back(num("stage.fill", "max_time", "s", "1.0", 0, kInf, true, false,
                  "Stop settling at this simulated time even if not settled (recorded)."));
  for (const char* st : {"stage.compact", "stage.unload"}) {
    v.push_back(num(st, "velocity", "m/s", "", 0, kInf, true, false,
                    "Upper-punch speed (down when compacting; up when unloading, until no particle touches the punch or it no longer pushes on the compact)."));
    v.push_back(num(st, "mass_scaling", "-", "", 1, 1e16, false, false,
                    std::string("Inertia factor s on m and I (weight stays m g); default: ") +
                        (std::string(st) == "stage.compact" ? "1." : "that of the previous stage.")));
    v.back().optional = true;
    v.push_back(integer(st, "max_steps", "0", 0, 1e12, "Safety limit on steps; 0 = none."));
    v.push_back(optional(num(st, "time_step_fraction", "-", "", 0, 1, true, false,
                             "This stage's fraction of the critical step; default: "
                             "time_step.fraction (a study of the compaction's step can then "
                             "continue one saved fill).")));
  }
  v.push_back(optional(num("stage.compact", "target_packing", "-", "", 0, 1, true, true,
                           "Stop when the mean packing fraction reaches this value.")));
  v.push_back(optional(num("stage.compact", "target_pressure", "Pa", "", 0, kInf, true, false,
                           "Stop when the upper-punch pressure reaches this value.")));
  {
    KeySpec s{"stage.compact", "snapshot_packings", KeyType::NumberList, "-", "[]"};
    s.lo = 0;
    s.hi = 1;
    s.lo_open = s.hi_open = true;
    s.doc = "Packing fractions at which a snapshot (particles + contacts) is written.";
    v.push_back(s);
  }
  v.push_back(integer("stage.hold", "steps", "", 1, 1e12,
                      "Walls held still for this many steps."));
  v.push_back(integer("stage.relax", "steps", "", 1, 1e12,
                      "Length of the relaxation with the walls still [steps]."));
  {
    KeySpec s{"stage.relax", "remove_die", KeyType::Bool, "-", "true"};
    s.doc = "Remove the die wall at the start of the relaxation (for good).";
    v.push_back(s);
  }
  v.push_back(num("stage.relax", "local_damping", "-", "0", 0, 1, false, true,
                  "Cundall local damping factor during the relaxation (0 = none)."));
  v.push_back(num("stage.relax", "mass_scaling", "-", "1", 1, 1e16, false, false,
                  "Inertia factor s during the relaxation (1 = real inertia)."));
  v.push_back(num("stage.compress", "velocity", "m/s", "", 0, kInf, true, false,
                  "Unconfined compression: upper-punch speed, down. The punch first moves onto "
                  "the compact's top; strain = punch displacement / that height, stress = punch "
                  "force / (pi D^2/4)."));
  v.push_back(num("stage.compress", "final_strain", "-", "0.08", 0, 0.9, true, false,
                  "Stop at this axial strain."));
  v.push_back(num("stage.compress", "post_peak_fraction", "-", "0", 0, 1, false, true,
                  "Stop once the stress has fallen below this fraction of its peak, the strain "
                  "is post_peak_strain times the strain at the peak and post_peak_broken of the "
                  "bonds have broken (0 = run to final_strain). The strength, its strain and "
                  "the bonds broken by the peak are the same bits as a run to final_strain "
                  "whenever the peak comes before the stop."));
  v.push_back(num("stage.compress", "post_peak_strain", "-", "1.25", 1, kInf, false, true,
                  "With post_peak_fraction: no stop before this multiple of the strain at the "
                  "peak (a flat or jagged maximum may rise again)."));
  v.push_back(num("stage.compress", "post_peak_broken", "-", "0.01", 0, 1, false, false,
                  "With post_peak_fraction: no stop before this fraction of the stage's bonds "
                  "has broken (the punch's first touch may break a bond and let go)."));
  v.push_back(num("stage.compress", "mass_scaling", "-", "1", 1, 1e16, false, false,
                  "Inertia factor s (the paper: none, 1)."));
  {
    KeySpec s{"stage.compress", "snapshot_strains", KeyType::NumberList, "-", "[]"};
    s.lo = 0;
    s.hi = 0.9;
    s.lo_open = s.hi_open = true;
    s.doc = "Axial strains at which a snapshot (particles, contacts, bonds) is written "
            "(the paper: 0.011, 0.0251, 0.0456, 0.0613).";
    v.push_back(s);
  }
  v.push_back(integer("stage.compress", "max_steps", "0", 0, 1e12,
                      "Safety limit on steps; 0 = none."));
  v.push_back(optional(num("stage.compress", "time_step_fraction", "-", "", 0, 1, true, false,
                           "This stage's fraction of the critical step; default: "
                           "time_step.fraction (a study of the compression's step can then "
                           "continue one saved compaction).")));
  v.push_back(num("stage.brazilian", "velocity", "m/s", "", 0, kInf, true, false,
                  "Diametral compression (Brazilian test): the compact is turned on its side, "
                  "(x, y, z) -> (x, -z, y), the die removed, the punches put on the lowest and "
                  "highest particles; the top one moves down at this speed. Strain = (D - punch "
                  "gap) / D, stress = 2 F / (pi D t), D and t the extents across the load and "
                  "along the axis of the compact (its largest set of bonded particles)."));
  v.push_back(num("stage.brazilian", "final_strain", "-", "0.1", 0, 0.9, true, false,
                  "Stop at this platen displacement / D."));
  v.push_back(num("stage.brazilian", "post_peak_fraction", "-", "0.5", 0, 1, false, true,
                  "Stop once bonds have broken and the force has fallen below this fraction "
                  "of its peak (0 = run to final_strain)."));
  v.push_back(num("stage.brazilian", "mass_scaling", "-", "1", 1, 1e16, false, false,
                  "Inertia factor s (1 = real inertia)."));
  {
    KeySpec s{"stage.brazilian", "snapshot_strains", KeyType::NumberList, "-", "[]"};
    s.lo = 0;
    s.hi = 0.9;
    s.lo_open = s.hi_open = true;
    s.doc = "Strains (platen displacement / D) at which a snapshot is written.";
    v.push_back(s);
  }
  v.push_back(integer("stage.brazilian", "max_steps", "0", 0, 1e12,
                      "Safety limit on steps; 0 = none."));
  v.push_back(optional(num("stage.brazilian", "time_step_fraction", "-", "", 0, 1, true, false,
                           "This stage's fraction of the critical step; default: "
                           "time_step.fraction.")));
  return v;
}
}  // namespace

const std::vector<KeySpec>& schema() {
  static const std::vector<KeySpec> s = build();
  return s;
}

const KeySpec* find_spec(const std::string& section, const std::string& key) {
  for (const auto& s : schema())
    if (s.section == section && s.key == key) return &s;
  return nullptr;
}

std::string describe_range(const KeySpec& s) {
  switch (s.type) {
    case KeyType::Choice: {
      std::string o = "one of ";
      for (std::size_t k = 0; k < s.choices.size(); ++k) o += (k ? ", " : "") + s.choices[k];
      return o;
    }
    case KeyType::Bool: return "true or false";
    case KeyType::String: return "a string";
    default: break;
  }
  std::string what = s.type == KeyType::Integer ? "an integer" : "a number";
  if (s.type == KeyType::NumberList) what = "a list of numbers, each";
  const bool has_lo = s.lo > -kInf, has_hi = s.hi < kInf;
  if (has_lo && has_hi)
    return fmt::format("{} with {:.12g} {} value {} {:.12g}", what, s.lo, s.lo_open ? "<" : "<=",
                       s.hi_open ? "<" : "<=", s.hi);
  if (has_lo) return fmt::format("{} {} {:.12g}", what, s.lo_open ? ">" : ">=", s.lo);
  if (has_hi) return fmt::format("{} {} {:.12g}", what, s.hi_open ? "<" : "<=", s.hi);
  return what;
}

std::string schema_markdown() {
  std::string o =
      "# Scene keys\n\nGenerated by `dem keys` from the solver's schema table "
      "(solver/scene/schema.cpp); a test keeps this file equal to that output.\n"
      "Units are SI. A key marked *required* has no default. Unknown keys are errors.\n"
      "`stages` is a list; each entry has a `type` and the keys of its `stage.<type>` "
      "section.\n";
  std::string cur = "\x01";
  for (const auto& s : schema()) {
    if (s.section != cur) {
      cur = s.section;
      o += fmt::format("\n## `{}`\n\n| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n",
                       cur.empty() ? "(top level)" : cur);
    }
    const std::string def = !s.def.empty() ? "`" + s.def + "`" : (s.optional ? "(see meaning)" : "*required*");
    o += fmt::format("| `{}` | {} | {} | {} | {} |\n", s.key, s.unit, def, describe_range(s), s.doc);
  }
  return o;
}

}  // namespace dem
