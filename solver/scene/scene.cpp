#include "scene/scene.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "integrate/time_step.hpp"
#include "scene/schema.hpp"
#include "scene/section.hpp"

namespace dem {

using namespace scene_reader;  // Section, suggest, duplicate_keys ...

Scene parse_scene(const std::string& text, const std::string& source) {
  Scene sc;
  sc.text = text;
  sc.source = source;
  std::vector<std::string> errs;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw SceneError(fmt::format("{}: not valid YAML: {}", source, e.what()));
  }
  if (!root.IsMap()) throw SceneError(fmt::format("{}: the scene must be a YAML mapping", source));
  duplicate_keys(root, "", errs);

  Section top(root, "", "", errs);
  sc.seed = static_cast<std::uint64_t>(top.integer("seed"));
  sc.gravity = top.number("gravity");

  Section parts(root["particles"], "particles", "particles", errs);
  if (!root["particles"]) errs.push_back("missing required section 'particles'");
  const bool from_file = parts.has("from_file");
  if (from_file) {
    std::filesystem::path f = parts.string("from_file");
    if (f.is_relative()) f = std::filesystem::path(source).parent_path() / f;
    sc.from_file = f.string();
    if (!std::filesystem::exists(f))
      errs.push_back(fmt::format("particles.from_file = '{}': no such file", sc.from_file));
    if (parts.has("count"))
      errs.push_back("particles.count is given but particles.from_file sets the particles; "
                     "remove one of them");
  } else {
    sc.count = parts.integer("count");
  }
  sc.d_min = parts.number("diameter_min");
  sc.d_max = parts.number("diameter_max");
  sc.particle.density = parts.number("density");
  sc.particle.youngs = parts.number("youngs_modulus");
  sc.particle.poisson = parts.number("poisson_ratio");
  parts.finish();
  if (sc.d_max < sc.d_min)
    errs.push_back(fmt::format("particles.diameter_max = {:g} is smaller than diameter_min = {:g}",
                               sc.d_max, sc.d_min));

  Section die(root["die"], "die", "die", errs);
  if (!root["die"]) errs.push_back("missing required section 'die'");
  sc.die_diameter = die.number("diameter");
  if (die.has("lid_z")) sc.lid_z = die.number("lid_z");
  die.finish();
  if (sc.die_diameter > 0 && sc.d_max > 0 && sc.die_diameter <= 2 * sc.d_max)
    errs.push_back(fmt::format("die.diameter = {:g} m must exceed 2 particles.diameter_max = {:g} m",
                               sc.die_diameter, 2 * sc.d_max));

  Section walls(root["walls"], "walls", "walls", errs);
  sc.wall = sc.particle;
  if (walls.has("youngs_modulus")) sc.wall.youngs = walls.number("youngs_modulus");
  if (walls.has("poisson_ratio")) sc.wall.poisson = walls.number("poisson_ratio");
  sc.wall_rigid = walls.boolean("rigid");
  walls.finish();

  Section contact(root["contact"], "contact", "contact", errs);
  sc.normal = contact.string("normal");
  sc.tangential = contact.string("tangential");
  sc.restitution = contact.number("restitution");
  sc.mu_pp = contact.number("friction_particle");
  sc.mu_pw = contact.number("friction_wall");
  sc.rolling = contact.string("rolling");
  if (contact.has("yield_pressure")) sc.yield_pressure = contact.number("yield_pressure");
  if (contact.has("rolling_friction")) sc.mu_roll = contact.number("rolling_friction");
  if (sc.normal == "thornton_ning" && sc.yield_pressure == 0)
    errs.push_back("contact.yield_pressure is required with contact.normal = thornton_ning "
                   "(the paper: 300e6 Pa)");
  if (sc.normal != "thornton_ning" && contact.has("yield_pressure"))
    errs.push_back(fmt::format("contact.yield_pressure is given but contact.normal = {} does not "
                               "use it; remove it or choose thornton_ning", sc.normal));
  if (sc.normal == "thornton_ning" && sc.restitution != 1)
    errs.push_back(fmt::format("contact.restitution = {:g}: thornton_ning has no dashpot (it "
                               "dissipates by plasticity); allowed: 1", sc.restitution));
  if (sc.rolling != "off" && !contact.has("rolling_friction"))
    errs.push_back(fmt::format("contact.rolling_friction is required with contact.rolling = {}",
                               sc.rolling));
  if (sc.rolling == "off" && contact.has("rolling_friction"))
    errs.push_back("contact.rolling_friction is given but contact.rolling = off does not use it");
  if (contact.has("rolling_regularisation")) {
    sc.rolling_regularisation = contact.string("rolling_regularisation");
    if (sc.rolling != "constant_torque")
      errs.push_back(fmt::format("contact.rolling_regularisation is given but contact.rolling = {} "
                                 "does not use it (only constant_torque does)", sc.rolling));
  }
  if (contact.has("rolling_stiffness")) {
    sc.rolling_stiffness = contact.number("rolling_stiffness");
    const bool spring = sc.rolling == "epsd" ||
                        (sc.rolling == "constant_torque" && sc.rolling_regularisation == "spring");
    if (!spring)
      errs.push_back(fmt::format("contact.rolling_stiffness is given but no rolling spring uses "
                                 "it (contact.rolling = {}{}); it applies to epsd and to "
                                 "constant_torque with rolling_regularisation = spring",
                                 sc.rolling,
                                 sc.rolling == "constant_torque" ? ", rolling_regularisation = step_cap" : ""));
  }
  if (sc.rolling != "off" && sc.tangential == "off")
    errs.push_back(fmt::format("contact.rolling = {} needs a tangential law: a frictionless "
                               "sphere does not roll; allowed: tangential mindlin_deresiewicz "
                               "or mindlin_incremental", sc.rolling));
  contact.finish();

  Section cap(root["capillary"], "capillary", "capillary", errs);
  sc.capillary = cap.string("model");
  sc.surface_tension = cap.number("surface_tension");
  sc.contact_angle = cap.number("contact_angle");
  sc.liquid_content = cap.number("liquid_content");
  sc.s_min = cap.has("s_min") ? cap.number("s_min") : 1e-3 * 0.25 * (sc.d_min + sc.d_max);
  sc.exact_wall_bridge = cap.string("wall_form") == "exact";
  if (sc.capillary == "off" && root["capillary"] && root["capillary"].IsMap())
    for (auto it = root["capillary"].begin(); it != root["capillary"].end(); ++it)
      if (!it->first.IsScalar() || it->first.Scalar() != "model")
        errs.push_back(fmt::format("capillary.{} is given but capillary.model = off does not use "
                                   "it; set model: pendular or remove it",
                                   show(it->first)));
  cap.finish();

  Section bs(root["bonds"], "bonds", "bonds", errs);
  sc.bonds = bs.string("model") == "parallel";
  sc.bond.lambda = bs.number("radius_multiplier");
  sc.bond.radius_reading = bs.string("radius_reading");
  sc.bond.youngs = bs.number("youngs_modulus");
  sc.bond.stiffness_ratio = bs.number("stiffness_ratio");
  sc.bond.strength = bs.number("strength");
  sc.bond.gap_tolerance = bs.number("gap_tolerance");
  if (!sc.bonds && root["bonds"] && root["bonds"].IsMap())
    for (auto it = root["bonds"].begin(); it != root["bonds"].end(); ++it)
      if (!it->first.IsScalar() || it->first.Scalar() != "model")
        errs.push_back(fmt::format("bonds.{} is given but bonds.model = off does not use it; set "
                                   "model: parallel or remove it",
                                   show(it->first)));
  bs.finish();

  Section ts(root["time_step"], "time_step", "time_step", errs);
  sc.max_overlap_ratio = ts.number("max_overlap_ratio");
  sc.unsafe_override = ts.boolean("unsafe_override");
  std::string limit;
  if (sc.d_min > 0 && sc.particle.density > 0 && sc.particle.youngs > 0 && sc.max_overlap_ratio > 0) {
    InteractionSpec pp = mix(sc.particle, sc.particle, 0, 1);
    InteractionSpec pw = sc.wall_rigid ? mix_rigid(sc.particle, 0, 1) : mix(sc.particle, sc.wall, 0, 1);
    for (InteractionSpec* sp : {&pp, &pw}) {
      sp->mu_roll = sc.rolling == "off" ? 0.0 : sc.mu_roll;
      sp->roll_stiffness = sc.rolling_stiffness;
      sp->roll_step_cap = sc.rolling == "constant_torque" && sc.rolling_regularisation == "step_cap";
    }
    const CriticalStep c = critical_step(sc.particle, 0.5 * sc.d_min, 0.5 * sc.d_max, 1.0, pp, pw,
                                         sc.max_overlap_ratio, sc.tangential != "off");
    limit = fmt::format("a fraction above 1 is a step above the stable limit dt_crit = {:.4g} s "
                        "without mass scaling ({}); time_step.unsafe_override: true forces it",
                        c.dt_crit, c.limiting);
  }
  sc.dt_fraction = ts.number("fraction", 0.2, !sc.unsafe_override, limit);
  if (sc.unsafe_override && !(sc.dt_fraction > 0 && sc.dt_fraction <= 1000))
    errs.push_back(fmt::format("time_step.fraction = {:g} is out of range even with "
                               "unsafe_override; allowed: 0 < value <= 1000", sc.dt_fraction));
  ts.finish();

  Section nb(root["neighbor"], "neighbor", "neighbor", errs);
  sc.skin = nb.has("skin") ? nb.number("skin") : 0.25 * sc.d_min;
  nb.finish();
  if (sc.bonds && sc.skin > 0 && sc.bond.gap_tolerance >= sc.skin)
    errs.push_back(fmt::format("bonds.gap_tolerance = {:g} m must be below the neighbour skin "
                               "neighbor.skin = {:g} m (the list must hold every pair to bond); "
                               "lower it or raise the skin",
                               sc.bond.gap_tolerance, sc.skin));

  Section out(root["output"], "output", "output", errs);
  sc.output_every = out.integer("every");
  sc.progress_seconds = out.number("progress_seconds");
  out.finish();

  Section ck(root["checkpoint"], "checkpoint", "checkpoint", errs);
  sc.checkpoint_every_steps = ck.integer("every_steps");
  sc.checkpoint_every_seconds = ck.number("every_seconds");
  ck.finish();

  YAML::Node st = root["stages"];
  if (!st || !st.IsSequence() || st.size() == 0) {
    errs.push_back("'stages' must be a non-empty list of stages, each with a 'type' (" +
                   join(find_spec("stage", "type")->choices) + ")");
  } else {
    bool untyped = false;  // a stage without its type: the order checks would only mislead
    for (std::size_t k = 0; k < st.size(); ++k) {
      const std::string path = fmt::format("stages[{}]", k);
      if (st[k].IsMap() && !st[k]["type"]) {
        const std::vector<std::string>& types = find_spec("stage", "type")->choices;
        std::string unknown;
        for (auto it = st[k].begin(); it != st[k].end(); ++it) {
          const std::string key = it->first.IsScalar() ? it->first.Scalar() : show(it->first);
          const bool known = find_spec("stage", key) ||
                             std::any_of(types.begin(), types.end(),
                                         [&](const std::string& t) { return find_spec("stage." + t, key); });
          if (!known)
            unknown += fmt::format("{}'{}'{}", unknown.empty() ? "" : ", ", key, suggest(key, {"type"}));
        }
        errs.push_back(fmt::format("missing required key '{}.type' (one of {}){}", path, join(types),
                                   unknown.empty() ? "" : "; unknown key " + unknown));
        untyped = true;
        continue;
      }
      Section gen(st[k], "stage", path, errs);
      StageSpec s;
      s.type = gen.string("type");
      s.name = gen.has("name") ? gen.string("name") : s.type;
      const std::string sec = "stage." + s.type;
      Section body(st[k], sec, path, errs);
      if (s.type == "fill") {
        s.packing = body.number("packing");
        s.gravity_scale = body.number("gravity_scale");
        s.local_damping = body.number("local_damping");
        s.ke_ratio = body.number("ke_ratio");
        s.max_time = body.number("max_time");
      } else if (s.type == "compact" || s.type == "unload") {
        s.velocity = body.number("velocity");
        const Real prev = sc.stages.empty() ? 1.0 : sc.stages.back().mass_scaling;
        s.mass_scaling = body.has("mass_scaling") ? body.number("mass_scaling")
                                                  : (s.type == "compact" ? 1.0 : prev);
        s.max_steps = body.integer("max_steps");
        if (body.has("time_step_fraction")) s.dt_fraction = body.number("time_step_fraction");
        if (s.type == "compact") {
          if (body.has("target_packing")) s.target_packing = body.number("target_packing");
          if (body.has("target_pressure")) s.target_pressure = body.number("target_pressure");
          s.snapshot_packings = body.numbers("snapshot_packings");
          if (s.target_packing == 0 && s.target_pressure == 0)
            errs.push_back(fmt::format("{}: a compact stage needs target_packing or "
                                       "target_pressure (its stop condition)", path));
          for (Real q : s.snapshot_packings)
            if (s.target_packing > 0 && q >= s.target_packing)
              errs.push_back(fmt::format("{}.snapshot_packings: {:g} is not below target_packing "
                                         "= {:g}, so it would never be reached",
                                         path, q, s.target_packing));
        }
      } else if (s.type == "hold") {
        s.steps = body.integer("steps");
        s.mass_scaling = sc.stages.empty() ? 1.0 : sc.stages.back().mass_scaling;
      } else if (s.type == "relax") {
        s.steps = body.integer("steps");
        s.remove_die = body.boolean("remove_die");
        s.local_damping = body.number("local_damping");
        s.mass_scaling = body.number("mass_scaling");
      } else if (s.type == "bond") {
        s.mass_scaling = sc.stages.empty() ? 1.0 : sc.stages.back().mass_scaling;
        if (!sc.bonds)
          errs.push_back(fmt::format("{}: a bond stage needs bonds.model = parallel (the bonds' "
                                     "parameters)", path));
      } else if (s.type == "compress" || s.type == "brazilian") {
        s.velocity = body.number("velocity");
        s.final_strain = body.number("final_strain");
        s.mass_scaling = body.number("mass_scaling");
        s.snapshot_strains = body.numbers("snapshot_strains");
        s.max_steps = body.integer("max_steps");
        if (body.has("time_step_fraction")) s.dt_fraction = body.number("time_step_fraction");
        s.post_peak_fraction = body.number("post_peak_fraction");
        if (s.type == "compress") {
          s.post_peak_strain = body.number("post_peak_strain");
          s.post_peak_broken = body.number("post_peak_broken");
        }
        for (Real q : s.snapshot_strains)
          if (q >= s.final_strain)
            errs.push_back(fmt::format("{}.snapshot_strains: {:g} is not below final_strain = {:g}, "
                                       "so it would never be reached", path, q, s.final_strain));
      }
      if (find_spec("stage", "type")->choices.end() !=
          std::find(find_spec("stage", "type")->choices.begin(),
                    find_spec("stage", "type")->choices.end(), s.type))
        body.finish({"type", "name"});
      // every stage has a distinct name (its output group)
      for (const auto& o : sc.stages)
        if (o.name == s.name)
          errs.push_back(fmt::format("{}: stage name '{}' is used twice; give one a 'name'", path,
                                     s.name));
      sc.stages.push_back(s);
    }
    // order: a fill first unless the particles come from a file, and only one fill
    for (std::size_t k = 0; k < sc.stages.size() && !untyped; ++k) {
      if (sc.stages[k].type == "fill" && (k != 0 || from_file))
        errs.push_back(fmt::format("stages[{}]: a fill stage must be the first stage and cannot "
                                   "be combined with particles.from_file", k));
      if (sc.stages[k].type == "unload" &&
          std::none_of(sc.stages.begin(), sc.stages.begin() + k,
                       [](const StageSpec& s) { return s.type == "compact"; }))
        errs.push_back(fmt::format("stages[{}]: an unload stage needs a compact stage before it", k));
      if (sc.stages[k].type == "bond" &&
          std::any_of(sc.stages.begin(), sc.stages.begin() + k,
                      [](const StageSpec& s) { return s.type == "bond"; }))
        errs.push_back(fmt::format("stages[{}]: bonds are made once; remove the second bond stage", k));
    }
    if (sc.bonds && !untyped && std::none_of(sc.stages.begin(), sc.stages.end(),
                                 [](const StageSpec& s) { return s.type == "bond"; }))
      errs.push_back("bonds.model = parallel but no stage of type 'bond' makes them; add one "
                     "(after relax) or set bonds.model: off");
    if (!from_file && !untyped && sc.stages.front().type != "fill")
      errs.push_back("stages[0]: without particles.from_file the first stage must be 'fill' "
                     "(it creates the particles)");
  }
  top.finish({"particles", "die", "walls", "contact", "capillary", "bonds", "time_step",
              "neighbor", "output", "checkpoint", "stages"});

  if (!errs.empty()) {
    std::string msg = fmt::format("{}: {} problem{} in the scene:", source, errs.size(),
                                  errs.size() > 1 ? "s" : "");
    for (const auto& e : errs) msg += "\n  - " + e;
    throw SceneError(msg);
  }
  return sc;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("cannot read scene file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), path);
}

}  // namespace dem
