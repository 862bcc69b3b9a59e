// Scene validation (solver/scene/*): every bad input is refused with a SceneError
// whose message names the key path, the value and what is allowed; a valid scene
// parses with the documented defaults.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

#include "core/types.hpp"
#include "scene/scene.hpp"
#include "scene/schema.hpp"

namespace {

const std::string kBase = R"(seed: 7
particles:
  count: 100
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.3e-3
walls:
  rigid: false
contact:
  normal: hertz
  friction_particle: 0.3
time_step:
  fraction: 0.2
stages:
  - type: fill
    gravity_scale: 1000.0
  - type: compact
    velocity: 5.0e-4
    target_packing: 0.7
    mass_scaling: 1.0e8
    snapshot_packings: [0.55, 0.65]
  - type: unload
    velocity: 5.0e-4
)";

/// `text` with the first occurrence of `from` replaced by `to` (which must exist).
std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "test bug: '" << from << "' not in the scene";
    return text;
  }
  std::string out = text;
  out.replace(at, from.size(), to);
  return out;
}
std::string edit(const std::string& from, const std::string& to) { return edit(kBase, from, to); }

/// The SceneError message for `text`, with a test failure if it parses or throws
/// anything else.
std::string refusal(const std::string& text) {
  try {
    dem::parse_scene(text, "bad.yaml");
  } catch (const dem::SceneError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-SceneError exception (would exit 1, not 2): " << e.what();
    return e.what();
  } catch (...) {
    ADD_FAILURE() << "threw a non-standard exception";
    return "";
  }
  ADD_FAILURE() << "scene was accepted:\n" << text;
  return "";
}

void expect_mentions(const std::string& msg, std::initializer_list<std::string> parts) {
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in:\n" << msg;
}

/// "N problem(s)" header of the message.
int problem_count(const std::string& msg) {
  const auto at = msg.find(": ");
  int n = -1;
  if (at != std::string::npos) std::sscanf(msg.c_str() + at + 2, "%d problem", &n);
  return n;
}

}  // namespace

TEST(SceneValid, BaseSceneParses) { EXPECT_NO_THROW(dem::parse_scene(kBase, "ok.yaml")); }

TEST(SceneValid, DocumentedDefaults) {
  const std::string minimal = R"(particles:
  count: 10
  diameter_min: 20.0e-6
  diameter_max: 40.0e-6
  density: 2500
  youngs_modulus: 1.0e9
  poisson_ratio: 0.25
die:
  diameter: 0.2e-3
stages:
  - type: fill
  - type: compact
    velocity: 1.0e-3
    target_pressure: 1.0e6
  - type: unload
    velocity: 1.0e-3
  - type: hold
    steps: 5
)";
  const dem::Scene s = dem::parse_scene(minimal, "min.yaml");
  EXPECT_EQ(s.text, minimal);
  EXPECT_EQ(s.source, "min.yaml");
  EXPECT_EQ(s.seed, 1u);
  EXPECT_DOUBLE_EQ(s.gravity, 9.81);
  EXPECT_EQ(s.count, 10);
  EXPECT_DOUBLE_EQ(s.d_min, 20e-6);
  EXPECT_DOUBLE_EQ(s.d_max, 40e-6);
  EXPECT_DOUBLE_EQ(s.particle.density, 2500);
  EXPECT_DOUBLE_EQ(s.particle.youngs, 1e9);
  EXPECT_DOUBLE_EQ(s.particle.poisson, 0.25);
  EXPECT_TRUE(s.from_file.empty());
  EXPECT_DOUBLE_EQ(s.die_diameter, 0.2e-3);
  EXPECT_EQ(s.lid_z, 0);
  // walls default to the particle material, not rigid
  EXPECT_DOUBLE_EQ(s.wall.youngs, 1e9);
  EXPECT_DOUBLE_EQ(s.wall.poisson, 0.25);
  EXPECT_DOUBLE_EQ(s.wall.density, 2500);
  EXPECT_FALSE(s.wall_rigid);
  EXPECT_EQ(s.normal, "hertz");
  EXPECT_EQ(s.tangential, "mindlin_deresiewicz");
  EXPECT_DOUBLE_EQ(s.restitution, 1.0);
  EXPECT_DOUBLE_EQ(s.mu_pp, 0.3);
  EXPECT_DOUBLE_EQ(s.mu_pw, 0.1);
  EXPECT_DOUBLE_EQ(s.dt_fraction, 0.2);
  EXPECT_DOUBLE_EQ(s.max_overlap_ratio, 0.05);
  EXPECT_DOUBLE_EQ(s.skin, 0.25 * 20e-6);  // default 0.25 diameter_min
  EXPECT_EQ(s.output_every, 200);
  EXPECT_DOUBLE_EQ(s.progress_seconds, 0.5);
  ASSERT_EQ(s.stages.size(), 4u);
  const auto& f = s.stages[0];
  EXPECT_EQ(f.type, "fill");
  EXPECT_EQ(f.name, "fill");  // name defaults to the type
  EXPECT_DOUBLE_EQ(f.packing, 0.3);
  EXPECT_DOUBLE_EQ(f.gravity_scale, 1);
  EXPECT_DOUBLE_EQ(f.local_damping, 0.7);
  EXPECT_DOUBLE_EQ(f.ke_ratio, 1e-4);
  EXPECT_DOUBLE_EQ(f.max_time, 1.0);
  const auto& c = s.stages[1];
  EXPECT_EQ(c.name, "compact");
  EXPECT_DOUBLE_EQ(c.velocity, 1e-3);
  EXPECT_DOUBLE_EQ(c.mass_scaling, 1.0);  // compact: default 1
  EXPECT_EQ(c.max_steps, 0);
  EXPECT_EQ(c.target_packing, 0);
  EXPECT_DOUBLE_EQ(c.target_pressure, 1e6);
  EXPECT_TRUE(c.snapshot_packings.empty());
  const auto& u = s.stages[2];
  EXPECT_EQ(u.name, "unload");
  EXPECT_DOUBLE_EQ(u.mass_scaling, 1.0);  // unload: that of the previous stage
  EXPECT_EQ(u.max_steps, 0);
  EXPECT_EQ(s.stages[3].steps, 5);
  EXPECT_EQ(s.stages[3].name, "hold");
}

TEST(SceneValid, DefaultsAgreeWithTheSchemaTable) {
  // The parsed defaults are the ones `dem keys` documents.
  const dem::Scene s = dem::parse_scene(kBase, "ok.yaml");
  auto def = [](const char* sec, const char* key) {
    const dem::KeySpec* k = dem::find_spec(sec, key);
    EXPECT_NE(k, nullptr) << sec << "." << key;
    return k ? std::stod(k->def) : -1.0;
  };
  EXPECT_DOUBLE_EQ(s.gravity, def("", "gravity"));
  EXPECT_DOUBLE_EQ(s.restitution, def("contact", "restitution"));
  EXPECT_DOUBLE_EQ(s.mu_pw, def("contact", "friction_wall"));
  EXPECT_DOUBLE_EQ(s.max_overlap_ratio, def("time_step", "max_overlap_ratio"));
  EXPECT_DOUBLE_EQ(double(s.output_every), def("output", "every"));
  EXPECT_DOUBLE_EQ(s.progress_seconds, def("output", "progress_seconds"));
  EXPECT_DOUBLE_EQ(s.stages[0].packing, def("stage.fill", "packing"));
  EXPECT_DOUBLE_EQ(s.stages[0].local_damping, def("stage.fill", "local_damping"));
  EXPECT_DOUBLE_EQ(s.stages[0].ke_ratio, def("stage.fill", "ke_ratio"));
  EXPECT_DOUBLE_EQ(s.stages[0].max_time, def("stage.fill", "max_time"));
  EXPECT_DOUBLE_EQ(double(s.stages[1].max_steps), def("stage.compact", "max_steps"));
}

TEST(SceneValid, UnloadInheritsMassScalingOfThePreviousStage) {
  // Documented: unload.mass_scaling defaults to "that of the previous stage".
  const dem::Scene s = dem::parse_scene(kBase, "ok.yaml");
  EXPECT_DOUBLE_EQ(s.stages[2].mass_scaling, 1e8);
}

TEST(SceneValid, UnloadAfterHoldInheritsTheCompactMassScaling) {
  // A hold stage runs at the mass scaling it inherits (Simulation::run_stage uses
  // sys_.mass_scaling for hold); the unload after it must inherit the same, as
  // documented, not the StageSpec's placeholder 1.
  const std::string text =
      edit("  - type: unload\n", "  - type: hold\n    steps: 10\n  - type: unload\n");
  const dem::Scene s = dem::parse_scene(text, "ok.yaml");
  ASSERT_EQ(s.stages.size(), 4u);
  ASSERT_EQ(s.stages[3].type, "unload");
  EXPECT_DOUBLE_EQ(s.stages[3].mass_scaling, 1e8)
      << "unload after compact(mass_scaling 1e8) + hold got mass_scaling "
      << s.stages[3].mass_scaling << " (the run then takes 1e4 x more steps)";
}

TEST(SceneValid, FromFileWithHoldFirst) {
  const auto dir = std::filesystem::temp_directory_path() / ("dem_scene_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "p.txt") << "0 0 0 3.75e-05 5.0e-05\n";
  const std::string text = R"(particles:
  from_file: p.txt
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.3e-3
  lid_z: 1.0e-4
stages:
  - type: hold
    steps: 3
)";
  const dem::Scene s = dem::parse_scene(text, (dir / "scene.yaml").string());
  EXPECT_EQ(std::filesystem::path(s.from_file), dir / "p.txt") << "relative to the scene file";
  EXPECT_DOUBLE_EQ(s.lid_z, 1e-4);
  EXPECT_EQ(s.count, 0);
  std::filesystem::remove_all(dir);
}

// ---- unknown keys -----------------------------------------------------------

TEST(SceneUnknown, KeyWithDidYouMean) {
  const auto msg = refusal(edit("friction_particle: 0.3", "frction_particle: 0.3"));
  expect_mentions(msg, {"unknown key 'contact.frction_particle'", "did you mean 'friction_particle'",
                        "allowed in 'contact'", "friction_wall", "restitution"});
}

TEST(SceneUnknown, StageKeyOfAnotherStageType) {
  // velocity belongs to compact/unload, not to fill
  const auto msg = refusal(edit("    gravity_scale: 1000.0\n", "    gravity_scale: 1000.0\n    velocity: 1.0\n"));
  expect_mentions(msg, {"unknown key 'stages[0].velocity'", "allowed in 'stages[0]'", "gravity_scale"});
}

TEST(SceneUnknown, StageKeyTypoWithDidYouMean) {
  const auto msg = refusal(edit("target_packing: 0.7", "target_packnig: 0.7"));
  expect_mentions(msg, {"unknown key 'stages[1].target_packnig'", "did you mean 'target_packing'"});
}

TEST(SceneUnknown, TopLevelSection) {
  const auto msg = refusal(kBase + "solver:\n  threads: 4\n");
  expect_mentions(msg, {"unknown key 'solver'", "allowed in '(top level)'", "particles", "stages",
                        "time_step"});
  const auto typo = refusal(edit("time_step:\n", "timestep:\n"));
  expect_mentions(typo, {"unknown key 'timestep'", "did you mean 'time_step'"});
}

TEST(SceneUnknown, NonScalarKey) {
  // A mapping key that is itself a list: still a SceneError (exit 2), not a
  // yaml-cpp conversion error escaping the parser (exit 1).
  const auto msg = refusal(edit("die:\n", "die:\n  ? [a, b]\n  : 1\n"));
  expect_mentions(msg, {"die"});
}

// ---- wrong types ------------------------------------------------------------

TEST(SceneType, StringForNumber) {
  const auto msg = refusal(edit("density: 5170.0", "density: heavy"));
  expect_mentions(msg, {"particles.density = 'heavy' is not a number", "a number with 0 < value <= 100000",
                        "Solid density"});
}

TEST(SceneType, NumberWithTrailingJunk) {
  const auto msg = refusal(edit("youngs_modulus: 9.0e9", "youngs_modulus: 9.0e9Pa"));
  expect_mentions(msg, {"particles.youngs_modulus = '9.0e9Pa' is not a number"});
}

TEST(SceneType, ListForNumber) {
  const auto msg = refusal(edit("density: 5170.0", "density: [5170.0, 5200.0]"));
  expect_mentions(msg, {"particles.density", "is not a number", "5170", "a number with 0 < value"});
}

TEST(SceneType, MappingForNumber) {
  const auto msg = refusal(edit("fraction: 0.2", "fraction: {value: 0.2}"));
  expect_mentions(msg, {"time_step.fraction", "is not a number", "0 < value <= 1"});
}

TEST(SceneType, NonBooleanRigid) {
  for (const char* v : {"maybe", "1", "[true]", "2.0"}) {
    SCOPED_TRACE(v);
    const auto msg = refusal(edit("rigid: false", std::string("rigid: ") + v));
    expect_mentions(msg, {"walls.rigid", "is not a boolean", "allowed: true or false"});
  }
}

TEST(SceneType, FractionalInteger) {
  const auto msg = refusal(edit("count: 100", "count: 100.5"));
  expect_mentions(msg, {"particles.count = '100.5' is not an integer", "an integer with 1 <= value"});
}

TEST(SceneType, ChoiceNotInList) {
  const auto msg = refusal(edit("normal: hertz", "normal: hooke"));
  expect_mentions(msg, {"contact.normal = 'hooke' is not allowed", "one of hertz"});
}

TEST(SceneType, TangentialChoiceWithDidYouMean) {
  const auto msg = refusal(edit("normal: hertz", "normal: hertz\n  tangential: mindlin_incremantal"));
  expect_mentions(msg, {"contact.tangential = 'mindlin_incremantal' is not allowed",
                        "one of mindlin_deresiewicz, mindlin_incremental, off",
                        "did you mean 'mindlin_incremental'"});
}

TEST(SceneType, ScalarForList) {
  const auto msg = refusal(edit("snapshot_packings: [0.55, 0.65]", "snapshot_packings: 0.55"));
  expect_mentions(msg, {"stages[1].snapshot_packings = '0.55' is not a list", "a list of numbers"});
}

TEST(SceneType, SectionNotAMapping) {
  const auto msg = refusal(edit("die:\n  diameter: 0.3e-3\n", "die: 0.3e-3\n"));
  expect_mentions(msg, {"'die' must be a mapping", "'0.3e-3'", "missing required key 'die.diameter'"});
}

TEST(SceneType, StagesNotAList) {
  const auto msg = refusal(kBase.substr(0, kBase.find("stages:")) + "stages:\n  type: fill\n");
  expect_mentions(msg, {"'stages' must be a non-empty list", "fill, compact, unload, hold"});
}

// ---- out of range -----------------------------------------------------------

TEST(SceneRange, PoissonRatio) {
  const auto msg = refusal(edit("poisson_ratio: 0.29", "poisson_ratio: 0.6"));
  expect_mentions(msg, {"particles.poisson_ratio = '0.6' is out of range",
                        "a number with -1 < value < 0.5"});
  // the bound itself is excluded
  expect_mentions(refusal(edit("poisson_ratio: 0.29", "poisson_ratio: 0.5")),
                  {"particles.poisson_ratio = '0.5' is out of range"});
}

TEST(SceneRange, NegativeFriction) {
  const auto msg = refusal(edit("friction_particle: 0.3", "friction_particle: -0.1"));
  expect_mentions(msg, {"contact.friction_particle = '-0.1' is out of range",
                        "a number with 0 <= value <= 10"});
}

TEST(SceneRange, TimeStepAboveTheStableLimit) {
  const auto msg = refusal(edit("fraction: 0.2", "fraction: 1.5"));
  expect_mentions(msg, {"time_step.fraction = '1.5' is out of range", "0 < value <= 1",
                        "critical step"});
  expect_mentions(refusal(edit("fraction: 0.2", "fraction: 0")),
                  {"time_step.fraction = '0' is out of range"});
  // exactly the critical step is allowed
  EXPECT_NO_THROW(dem::parse_scene(edit("fraction: 0.2", "fraction: 1"), "ok.yaml"));
}

TEST(SceneRange, NonFiniteNumbers) {
  for (const char* v : {".inf", "nan", ".nan", "1e400"}) {
    SCOPED_TRACE(v);
    const auto msg = refusal(edit("density: 5170.0", std::string("density: ") + v));
    expect_mentions(msg, {"particles.density", "a number with 0 < value <= 100000"});
  }
}

TEST(SceneRange, StageValues) {
  expect_mentions(refusal(edit("target_packing: 0.7", "target_packing: 1.2")),
                  {"stages[1].target_packing = '1.2' is out of range", "0 < value < 1"});
  expect_mentions(refusal(edit("gravity_scale: 1000.0", "gravity_scale: 1000.0\n    local_damping: 1.0")),
                  {"stages[0].local_damping = '1.0' is out of range", "0 <= value < 1"});
  expect_mentions(refusal(edit("mass_scaling: 1.0e8", "mass_scaling: 0.5")),
                  {"stages[1].mass_scaling = '0.5' is out of range", "1 <= value <= 1e+16"});
  expect_mentions(refusal(edit("snapshot_packings: [0.55, 0.65]", "snapshot_packings: [0.55, 1.5]")),
                  {"stages[1].snapshot_packings[1] = '1.5' is out of range"});
  expect_mentions(refusal(edit("count: 100", "count: 0")),
                  {"particles.count = '0' is out of range", "1 <= value"});
  expect_mentions(refusal(edit("seed: 7", "seed: -1")), {"seed = '-1' is out of range"});
}

// ---- missing ----------------------------------------------------------------

TEST(SceneMissing, RequiredKey) {
  const auto msg = refusal(edit("  density: 5170.0\n", ""));
  expect_mentions(msg, {"missing required key 'particles.density'", "kg/m^3", "a number with 0 < value"});
  EXPECT_EQ(problem_count(msg), 1) << msg;
}

TEST(SceneMissing, NullValueCountsAsMissing) {
  const auto msg = refusal(edit("  density: 5170.0\n", "  density:\n"));
  expect_mentions(msg, {"missing required key 'particles.density'"});
}

TEST(SceneMissing, RequiredSectionAndStageKeys) {
  const auto msg = refusal(edit("die:\n  diameter: 0.3e-3\n", ""));
  expect_mentions(msg, {"missing required section 'die'", "missing required key 'die.diameter'"});
  expect_mentions(refusal(edit("    velocity: 5.0e-4\n    target_packing", "    target_packing")),
                  {"missing required key 'stages[1].velocity'", "m/s"});
  expect_mentions(refusal(edit("  - type: compact\n", "  - name: press\n")),
                  {"missing required key 'stages[1].type'", "one of fill, compact, unload, hold"});
}

// ---- impossible combinations --------------------------------------------------

TEST(SceneCombination, DiameterMaxBelowMin) {
  const auto msg = refusal(edit("diameter_max: 75.0e-6", "diameter_max: 20.0e-6"));
  expect_mentions(msg, {"particles.diameter_max = 2e-05", "smaller than diameter_min = 2.5e-05"});
  EXPECT_NO_THROW(dem::parse_scene(edit("diameter_max: 75.0e-6", "diameter_max: 25.0e-6"), "ok"))
      << "equal diameters (monodisperse) are allowed";
}

TEST(SceneCombination, DieNotWiderThanTwoParticles) {
  const auto msg = refusal(edit("diameter: 0.3e-3", "diameter: 0.1e-3"));
  expect_mentions(msg, {"die.diameter = 0.0001 m", "must exceed 2 particles.diameter_max = 0.00015 m"});
  // exactly 2 diameter_max is refused too
  expect_mentions(refusal(edit("diameter: 0.3e-3", "diameter: 150.0e-6")), {"die.diameter = 0.00015 m"});
}

TEST(SceneCombination, CompactWithoutStopCondition) {
  const auto msg = refusal(edit("    target_packing: 0.7\n", ""));
  expect_mentions(msg, {"stages[1]", "needs target_packing or target_pressure"});
  // the snapshot packings are then fine, only the stop condition is missing
  EXPECT_EQ(problem_count(msg), 1) << msg;
  EXPECT_NO_THROW(dem::parse_scene(edit("target_packing: 0.7", "target_pressure: 1.0e8"), "ok"));
}

TEST(SceneCombination, SnapshotNotBelowTarget) {
  const auto msg = refusal(edit("snapshot_packings: [0.55, 0.65]", "snapshot_packings: [0.55, 0.7, 0.75]"));
  expect_mentions(msg, {"stages[1].snapshot_packings", "0.7 is not below target_packing = 0.7",
                        "0.75 is not below target_packing = 0.7"});
  EXPECT_EQ(problem_count(msg), 2) << msg;
}

TEST(SceneCombination, UnloadWithoutCompactBefore) {
  const std::string text = edit(edit("  - type: compact\n    velocity: 5.0e-4\n    target_packing: 0.7\n"
                                     "    mass_scaling: 1.0e8\n    snapshot_packings: [0.55, 0.65]\n",
                                     ""),
                                "  - type: unload\n", "  - type: hold\n    steps: 10\n  - type: unload\n");
  const auto msg = refusal(text);
  expect_mentions(msg, {"stages[2]", "an unload stage needs a compact stage before it"});
  EXPECT_EQ(problem_count(msg), 1) << msg;
}

TEST(SceneCombination, FillNotFirst) {
  const auto msg = refusal(kBase + "  - type: fill\n    name: refill\n");
  expect_mentions(msg, {"stages[3]", "a fill stage must be the first stage"});
  EXPECT_EQ(problem_count(msg), 1) << msg;
}

TEST(SceneCombination, FillWithFromFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("dem_scene_ff_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "p.txt") << "0 0 0 3.75e-05 5.0e-05\n";
  const auto msg = refusal(edit("  count: 100\n", "  from_file: " + (dir / "p.txt").string() + "\n"));
  expect_mentions(msg, {"stages[0]", "cannot be combined with particles.from_file"});
  std::filesystem::remove_all(dir);
}

TEST(SceneCombination, FromFileMissing) {
  const auto msg = refusal(edit("  count: 100\n", "  from_file: /nonexistent/dir/p.txt\n"));
  expect_mentions(msg, {"particles.from_file = '/nonexistent/dir/p.txt': no such file"});
}

TEST(SceneCombination, FirstStageNotFillWithoutFromFile) {
  const std::string text =
      edit("  - type: fill\n    gravity_scale: 1000.0\n", "  - type: hold\n    steps: 5\n");
  const auto msg = refusal(text);
  expect_mentions(msg, {"stages[0]", "without particles.from_file the first stage must be 'fill'"});
  EXPECT_EQ(problem_count(msg), 1) << msg;
}

TEST(SceneCombination, DuplicateStageNames) {
  const auto msg = refusal(kBase + "  - type: compact\n    velocity: 1.0e-4\n    target_packing: 0.75\n");
  expect_mentions(msg, {"stages[3]", "stage name 'compact' is used twice"});
  // an explicit name that collides with another stage's default name
  expect_mentions(refusal(edit("  - type: unload\n", "  - type: unload\n    name: fill\n")),
                  {"stages[2]", "stage name 'fill' is used twice"});
  // distinct names make the same stages valid
  EXPECT_NO_THROW(dem::parse_scene(
      kBase + "  - type: compact\n    name: recompact\n    velocity: 1.0e-4\n    target_packing: 0.75\n",
      "ok"));
}

TEST(SceneCombination, UnknownStageType) {
  const auto msg = refusal(edit("  - type: unload\n", "  - type: squeeze\n"));
  expect_mentions(msg, {"stages[2].type = 'squeeze' is not allowed", "one of fill, compact, unload, hold"});
  expect_mentions(refusal(edit("  - type: compact\n", "  - type: compactt\n")),
                  {"stages[1].type = 'compactt'", "did you mean 'compact'"});
}

// ---- not YAML / not a scene -------------------------------------------------

TEST(SceneYaml, InvalidYaml) {
  const auto msg = refusal(edit("snapshot_packings: [0.55, 0.65]", "snapshot_packings: [0.55, 0.65"));
  expect_mentions(msg, {"bad.yaml", "not valid YAML", "line"});
  expect_mentions(refusal("particles:\n  count: 1\n bad indent: 2\n"), {"not valid YAML"});
}

TEST(SceneYaml, NotAMapping) {
  expect_mentions(refusal("- 1\n- 2\n"), {"the scene must be a YAML mapping"});
  expect_mentions(refusal(""), {"the scene must be a YAML mapping"});
}

// An unreadable file is an I/O error (exit 1), not an invalid scene (exit 2).
TEST(SceneYaml, UnreadableFile) {
  try {
    dem::load_scene("/nonexistent/scene.yaml");
    ADD_FAILURE() << "no error";
  } catch (const dem::SceneError& e) {
    ADD_FAILURE() << "reported as an invalid scene: " << e.what();
  } catch (const std::runtime_error& e) {
    expect_mentions(e.what(), {"/nonexistent/scene.yaml"});
  }
}

// ---- several problems at once ---------------------------------------------------

TEST(SceneMultiple, AllProblemsInOneMessage) {
  std::string text = edit("poisson_ratio: 0.29", "poisson_ratio: 0.6");
  text = edit(text, "friction_particle: 0.3", "frction_particle: -0.1");
  text = edit(text, "  density: 5170.0\n", "");
  text = edit(text, "fraction: 0.2", "fraction: 1.5");
  text = edit(text, "rigid: false", "rigid: maybe");
  text = edit(text, "snapshot_packings: [0.55, 0.65]", "snapshot_packings: [0.55, 0.8]");
  const auto msg = refusal(text);
  expect_mentions(msg, {"bad.yaml: 6 problems in the scene:", "particles.poisson_ratio = '0.6'",
                        "unknown key 'contact.frction_particle'",
                        "missing required key 'particles.density'", "time_step.fraction = '1.5'",
                        "walls.rigid = 'maybe'", "0.8 is not below target_packing"});
  EXPECT_EQ(problem_count(msg), 6) << msg;
  // one problem per line
  std::size_t lines = 0;
  for (std::size_t at = 0; (at = msg.find("\n  - ", at)) != std::string::npos; ++at) ++lines;
  EXPECT_EQ(lines, 6u) << msg;
}

// ---- keys given twice, a stage without its type -----------------------------

TEST(SceneDuplicate, TopLevelKeyGivenTwiceNamesBothLines) {
  const auto msg = refusal(kBase + "seed: 8\n");
  expect_mentions(msg, {"key 'seed' is given twice (lines 1 and 28)", "keep one"});
}

TEST(SceneDuplicate, NestedAndStageKeysGivenTwice) {
  const auto in_section = refusal(edit("  density: 5170.0\n", "  density: 5170.0\n  density: 3000.0\n"));
  expect_mentions(in_section, {"key 'particles.density' is given twice (lines 6 and 7)"});
  const auto in_stage = refusal(edit("    velocity: 5.0e-4\n    target_packing: 0.7\n",
                                     "    velocity: 5.0e-4\n    target_packing: 0.7\n    velocity: 1.0e-3\n"));
  expect_mentions(in_stage, {"key 'stages[1].velocity' is given twice"});
}

TEST(SceneType, StageWithAMisspeltTypeKeyNamesItAndSuggestsType) {
  const auto msg = refusal(edit("  - type: fill\n", "  - typex: fill\n"));
  expect_mentions(msg, {"missing required key 'stages[0].type' (one of fill, compact", "unknown key 'typex' (did you mean 'type'?)"});
  // no consequences of the missing type: the first stage is not reported as "not a fill"
  EXPECT_EQ(msg.find("must be 'fill'"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("gravity_scale"), std::string::npos) << "a fill key is no unknown key: " << msg;
}
