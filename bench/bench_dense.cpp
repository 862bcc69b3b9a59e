// Dense-packing throughput benchmark (../shared/bench/README.md scene): 10,000
// particles of the paper's size distribution at packing 0.657 in the 1 mm die,
// Hertz + Mindlin with history, dashpot for e = 0.5, dt = 1.0349e-8 s, skin 12.5 um.
// Prints particle-steps per second at 1 and 2 threads, best of `--repeat` runs, and
// where the time goes. Not a test: it asserts nothing.
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "contact/law_select.hpp"
#include "stages/simulation.hpp"

namespace {

// The same Hertz-Mindlin physics written without the slot machinery: no Off
// types, no rolling or bridge slots. If the composed law costs nothing, the two
// rows agree within noise.
struct LeanHertzMindlin {
  struct Params {
    dem::NormalHertz::Params n;
    dem::TangentialParams t;
  };
  struct History {
    dem::TangentialMindlinPaper::History t;
  };
  static constexpr bool kTorque = true;
  static constexpr bool kMoments = false;
  static constexpr bool kReachesBeyondContact = false;
  static std::string name() { return "lean hertz+mindlin"; }
  static Params make(const dem::InteractionSpec& s) {
    return {dem::NormalHertz::Params::make(s), dem::TangentialParams::make(s)};
  }
  // The engine's interface for laws that act apart or carry moments: nothing here.
  static bool bridged(const History&) { return false; }
  static void swap_ends(History& h) { dem::TangentialMindlinPaper::swap_ends(h.t); }
  static dem::Real flat_radius(const History&, dem::Real r_star, dem::Real delta) {
    return std::sqrt(r_star * std::max<dem::Real>(delta, 0));
  }
  static bool moments_capped(const Params&) { return false; }
  static void quarter_turn(History& h) { dem::QuarterTurn<dem::TangentialMindlinPaper>::apply(h.t); }
  static dem::Vec3 limit_moments(const dem::Vec3& m, const dem::Vec3&, dem::Real, dem::Real) { return m; }
  static dem::PairForce eval_separated(const dem::ContactGeometry&, const Params&, History& h) {
    h = {};
    dem::PairForce out{};
    out.f.setZero();
    return out;
  }
  static dem::PairForce eval(const dem::ContactGeometry& g, const Params& p, History& h, dem::Real dt) {
    dem::NormalHertz::History nh;
    const dem::NormalResult nr = dem::NormalHertz::eval(g, p.n, nh);
    const dem::Vec3 ft = dem::TangentialMindlinPaper::eval(g, p.t, h.t, nr, dt);
    dem::PairForce out;
    out.f = -nr.fn * g.n + ft;
    out.arm = g.n.cross(ft);
    out.fn = nr.fn;
    out.ft = ft.norm();
    out.energy = nr.energy;
    return out;
  }
};

}  // namespace

// The same lane form as the composed law's (contact/lane_laws.hpp): the rows compare
// the composition, not one kernel against another.
template <>
struct dem::LaneKernel<LeanHertzMindlin>
    : dem::LaneKernel<dem::ContactLaw<dem::NormalHertz, dem::TangentialMindlinPaper>> {};

namespace {

// The paper's full contact physics on the same packing, with its rolling law (constant_torque)
// or another (--rolling), its normal law (thornton_ning) or Hertz with Tsuji damping for e = 0.5
// (--normal).
std::string paper_physics_text(const std::string& rolling, bool dry, const std::string& normal,
                               const std::string& tangential) {
  const std::string roll =
      rolling == "off" ? "rolling: \"off\"" : fmt::format("rolling: {}, rolling_friction: 0.2", rolling);
  const std::string norm =
      normal == "hertz" ? "normal: hertz, restitution: 0.5" : "normal: thornton_ning, yield_pressure: 300.0e6";
  return fmt::format(R"(contact: {{{}, tangential: {},
          friction_particle: 0.3, friction_wall: 0.1, {}}}
{})",
                     norm, tangential, roll,
                     dry ? "" : "capillary: {model: pendular, surface_tension: 0.073, liquid_content: 0.05}\n");
}

std::string scene_text(const std::string& packing, const std::string& tangential,
                       bool paper_physics = false, const std::string& rolling = "constant_torque",
                       bool dry = false, const std::string& normal = "thornton_ning") {
  std::string contact =
      paper_physics ? paper_physics_text(rolling, dry, normal, tangential)
                    : fmt::format("contact: {{normal: hertz, tangential: {}, restitution: 0.5, "
                                  "friction_particle: 0.3, friction_wall: 0.1}}\n",
                                  tangential);
  return fmt::format(R"(seed: 1
gravity: 9.81
particles: {{from_file: "{}", diameter_min: 25.0e-6, diameter_max: 75.0e-6, density: 5170,
            youngs_modulus: 9.0e9, poisson_ratio: 0.29}}
die: {{diameter: 1.0e-3, lid_z: 1.239236907e-3}}
{}neighbor: {{skin: 12.5e-6}}
stages:
  - {{type: hold, steps: 1}}
)",
                     packing, contact);
}

struct Result {
  double pss = 0;
  dem::KernelTimes t;
  double contacts_per_particle = 0;
  long builds = 0;
  double seconds = 0;
  double pairs_per_particle = 0;
};

enum class Row { kFull, kLean, kPaper };

Result run_once(const dem::Scene& scene, int threads, long warm, long steps, Row row) {
  const bool lean = row == Row::kLean;
  omp_set_num_threads(threads);
  dem::Simulation sim(scene);
  dem::System& sys = sim.system();
  const dem::Real dt = 1.0349e-8;  // the scene's prescribed step (20 % of the Rayleigh step)
  std::unique_ptr<dem::EngineBase> eng;
  if (lean)
    eng = std::make_unique<dem::Engine<LeanHertzMindlin>>(LeanHertzMindlin::make(sim.pp_spec()),
                                                           LeanHertzMindlin::make(sim.pw_spec()),
                                                           scene.skin, 0.0);
  else
    eng = dem::make_engine({scene.normal, scene.tangential, scene.rolling,
                            scene.capillary == "off" ? "off" : "pendular"},
                           sim.pp_spec(), sim.pw_spec(), scene.skin, sim.reach());
  eng->prime(sys, dt);
  for (long k = 0; k < warm; ++k) eng->step(sys, dt);
  const dem::KernelTimes t0 = eng->times();
  const long b0 = eng->list_builds();
  const double w0 = omp_get_wtime();
  for (long k = 0; k < steps; ++k) eng->step(sys, dt);
  Result r;
  r.seconds = omp_get_wtime() - w0;
  r.pss = double(sys.p.size()) * steps / r.seconds;
  const dem::KernelTimes& t1 = eng->times();
  r.t = {t1.neighbor - t0.neighbor, t1.pairs - t0.pairs, t1.gather_walls - t0.gather_walls,
         t1.integrate - t0.integrate};
  r.builds = eng->list_builds() - b0;
  const dem::Observables o = eng->observe(sys);
  r.contacts_per_particle = 2.0 * o.n_contacts / sys.p.size();
  r.pairs_per_particle = double(eng->list_pairs()) / sys.p.size();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Dense 10k-particle Hertz-Mindlin throughput benchmark"};
  std::string packing = std::string(DEM_SOURCE_DIR) + "/../shared/bench/dense10k.txt";
  long warm = 2000, steps = 15000;
  int repeat = 2;
  std::vector<int> thread_counts{1, 2};
  bool full_only = false, paper_only = false;
  std::string tangential = "mindlin_deresiewicz";
  std::string rolling = "constant_torque";
  bool dry = false;
  std::string normal = "thornton_ning";
  app.add_option("--packing", packing, "id x y z d file");
  app.add_option("--warmup", warm, "untimed steps");
  app.add_option("--steps", steps, "timed steps");
  app.add_option("--repeat", repeat, "runs per row; the best is reported");
  app.add_option("--threads", thread_counts, "thread counts of the rows");
  app.add_flag("--full-only", full_only, "only the full build's Hertz-Mindlin rows");
  app.add_flag("--paper-only", paper_only, "only the paper physics rows");
  app.add_option("--tangential", tangential,
                 "tangential law of the full build's and the paper physics rows (off: a law without "
                 "a lane form, through the scalar loop)")
      ->check(CLI::IsMember({"mindlin_deresiewicz", "mindlin_incremental", "off"}));
  app.add_option("--rolling", rolling, "rolling law of the paper physics rows")
      ->check(CLI::IsMember({"constant_torque", "epsd", "off"}));
  app.add_flag("--dry", dry, "paper physics rows without the liquid bridges");
  app.add_option("--normal", normal, "normal law of the paper physics rows (hertz: Tsuji damping for e = 0.5)")
      ->check(CLI::IsMember({"thornton_ning", "hertz"}));
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(packing)) {
    fmt::print(stderr, "packing file {} not found (--packing)\n", packing);
    return 1;
  }
  const dem::Scene scene = dem::parse_scene(scene_text(std::filesystem::absolute(packing).string(),
                                                       tangential),
                                            "bench");
  fmt::print("dense benchmark: {} warm-up + {} timed steps, best of {}\n", warm, steps, repeat);
  fmt::print("{:<34} {:>7} {:>14} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>7}\n", "build", "threads",
             "particle-st/s", "neigh%", "pairs%", "gath+w%", "integ%", "Z", "builds", "pairs/N");
  const dem::Scene paper = dem::parse_scene(
      scene_text(std::filesystem::absolute(packing).string(), tangential, true, rolling, dry, normal),
      "bench-paper");
  for (Row row : {Row::kFull, Row::kLean, Row::kPaper}) {
    if (row != Row::kFull && full_only) continue;
    if (row != Row::kPaper && paper_only) continue;
    if (row == Row::kLean && tangential != "mindlin_deresiewicz") continue;  // other physics
    const bool lean = row == Row::kLean;
    for (int th : thread_counts) {
      Result best;
      for (int k = 0; k < repeat; ++k) {
        Result r = run_once(row == Row::kPaper ? paper : scene, th, warm, steps, row);
        if (r.pss > best.pss) best = r;
      }
      const double tot = best.t.total();
      fmt::print("{:<34} {:>7} {:>14.4g} {:>8.1f} {:>8.1f} {:>8.1f} {:>8.1f} {:>7.2f} {:>7} {:>7.2f}\n",
                 row == Row::kPaper ? (rolling == "constant_torque" && !dry && normal == "thornton_ning" &&
                                               tangential == "mindlin_deresiewicz"
                                    ? std::string("paper physics (TN+MD+rolling+cap.)")
                                    : fmt::format("paper physics, {}{}rolling {}{}", normal == "hertz" ? "Hertz, " : "",
                                                  tangential == "mindlin_deresiewicz" ? "" : tangential + ", ",
                                                  rolling, dry ? ", dry" : ""))
                 : lean             ? std::string("lean Hertz-Mindlin (no slots)")
                                    : std::string("full build (std::visit, Off slots)"),
                 th,
                 best.pss, 100 * best.t.neighbor / tot, 100 * best.t.pairs / tot,
                 100 * best.t.gather_walls / tot, 100 * best.t.integrate / tot,
                 best.contacts_per_particle, best.builds, best.pairs_per_particle);
      std::fflush(stdout);
    }
  }
  return 0;
}
