// bond: no steps; a parallel bond between every pair that touches now (within the gap
// tolerance). Writes the run's /bonds attributes and its own record.
#include <algorithm>

#include <fmt/format.h>

#include "integrate/engine.hpp"
#include "stages/simulation.hpp"

namespace dem {
namespace {

class Bond final : public Stage {
 public:
  using Stage::Stage;
  bool takes_steps() const override { return false; }
  bool makes_bonds() const override { return true; }

  void begin(StageContext& c) const override {
    const Scene& sc = c.scene();
    System& sys = c.sys();
    RunRecord& rec = c.record();
    const std::size_t within = c.engine().create_bonds(sys, sc.bond);
    const BondSet& b = *c.engine().bonds();
    Real rsum = 0, rmin = b.size() ? b.radius(0) : 0, rmax = 0, lsum = 0;
    for (std::size_t k = 0; k < b.size(); ++k) {
      rsum += b.radius(k);
      rmin = std::min(rmin, b.radius(k));
      rmax = std::max(rmax, b.radius(k));
      lsum += b.length0(k);
    }
    const Real nb = std::max<Real>(1, Real(b.size()));
    rec.bonds.present = true;
    rec.bonds.num_attrs = {{"created", double(b.size())},
                           {"pairs_within_tolerance", double(within)},
                           {"created_time", sys.time},
                           {"created_step", double(sys.step)},
                           {"radius_multiplier", sc.bond.lambda},
                           {"youngs_modulus", sc.bond.youngs},
                           {"stiffness_ratio", sc.bond.stiffness_ratio},
                           {"strength", sc.bond.strength},
                           {"gap_tolerance", sc.bond.gap_tolerance},
                           {"radius_mean", rsum / nb},
                           {"radius_min", rmin},
                           {"radius_max", rmax},
                           {"length_mean", lsum / nb},
                           {"bonds_per_particle", 2.0 * b.size() / std::max<std::size_t>(1, sys.p.size())}};
    rec.bonds.str_attrs = {
        {"radius_reading", sc.bond.radius_reading},
        {"radius_definition",
         sc.bond.radius_reading == "contact"
             ? "R_b = lambda sqrt(R* delta_max): the flattened contact left by the compaction"
             : "R_b = lambda min(R_i, R_j)"},
        {"failure", "tension: -F_n/A + |M_b| R_b/I >= sigma_b; shear: |F_s|/A + |M_t| R_b/J >= "
                    "sigma_b; both in one step: the larger names the mode"}};
    StageRecord& r = c.run().r;
    r.ts = c.new_series();
    c.sample(c.engine().observe(sys));
    c.snapshot(spec().name + "_end");
    r.num_attrs = {{"bonds_created", double(b.size())},
                   {"pairs_within_tolerance", double(within)},
                   {"mass_scaling", sys.mass_scaling},
                   {"steps", 0.0},
                   {"wall_time_s", c.stage_wall_s()}};
    r.str_attrs = {{"stop_reason", "bonded"}, {"radius_reading", sc.bond.radius_reading}};
    rec.stages.push_back(std::move(r));
  }

  // never called: the stage takes no steps
  StepCheck after_step(StageContext&, long) const override { return {"bonded"}; }

  std::string summary(const StageRecord& r) const override {
    return fmt::format("  {} ({:.0f} bonds)", r.name, r.num_attrs.at("bonds_created"));
  }
};

}  // namespace

std::unique_ptr<Stage> make_bond(const StageSpec& s) { return std::make_unique<Bond>(s); }

}  // namespace dem
