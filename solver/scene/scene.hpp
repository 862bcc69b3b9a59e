#pragma once
// A validated scene: every value checked against the schema before any work.
#include <string>
#include <vector>

#include "bonds/parallel_bond.hpp"
#include "core/system.hpp"

namespace dem {

struct StageSpec {
  std::string type;  // fill | compact | unload | hold | relax | bond | compress | brazilian
  std::string name;
  // fill
  Real packing = 0.3, gravity_scale = 1, local_damping = 0.7, ke_ratio = 1e-4, max_time = 1;
  // compact / unload
  Real velocity = 0;
  Real mass_scaling = 1;
  Real target_packing = 0;   // 0 = not set
  Real target_pressure = 0;  // 0 = not set
  std::vector<Real> snapshot_packings;
  long max_steps = 0;
  // hold, relax
  long steps = 0;
  // relax (also local_damping, mass_scaling)
  bool remove_die = true;
  // compress (also velocity, mass_scaling, max_steps)
  Real final_strain = 0.08;
  std::vector<Real> snapshot_strains;
  Real dt_fraction = 0;  // compact, unload, compress: its own time-step fraction; 0 = the scene's
  // brazilian (also velocity, final_strain, mass_scaling, snapshot_strains, max_steps, dt_fraction)
  Real post_peak_fraction = 0.5;
  Real post_peak_strain = 1.25;   // compress: the stop waits until strain >= this x strain at peak
  Real post_peak_broken = 0.01;   // compress: ... and this fraction of its bonds has broken
};

struct Scene {
  std::string text;    // the scene file as given
  std::string source;  // its path
  std::uint64_t seed = 1;
  Real gravity = 9.81;
  long count = 0;
  Real d_min = 0, d_max = 0;
  Material particle;
  std::string from_file;  // resolved path, empty if none
  Real die_diameter = 0;
  Real lid_z = 0;  // 0 = not set
  Material wall;
  bool wall_rigid = false;
  std::string normal = "hertz", tangential = "mindlin_deresiewicz";
  Real restitution = 1, mu_pp = 0.3, mu_pw = 0.1;
  Real yield_pressure = 0;
  std::string rolling = "off";
  Real mu_roll = 0;
  std::string rolling_regularisation = "spring";  // constant_torque: spring | step_cap
  Real rolling_stiffness = 2.25;                  // kappa of the rolling springs
  std::string capillary = "off";
  Real surface_tension = 0.073, contact_angle = 0, liquid_content = 0.05, s_min = 0;
  bool exact_wall_bridge = false;
  bool bonds = false;  // bonds.model = parallel
  BondSpec bond;
  Real dt_fraction = 0.2, max_overlap_ratio = 0.05;
  bool unsafe_override = false;  // accept a step above the stable limit (stability studies)
  Real skin = 0;
  long output_every = 200;
  long checkpoint_every_steps = 0;
  Real checkpoint_every_seconds = 0;
  Real progress_seconds = 0.5;
  std::vector<StageSpec> stages;
};

/// Parse and validate; throws SceneError listing every problem found.
Scene parse_scene(const std::string& text, const std::string& source = "<scene>");
Scene load_scene(const std::string& path);

}  // namespace dem
