// compress: unconfined compression. The punch is put on the compact's highest particle, then
// moves down to final_strain; the peak stress is the compact's strength. With post_peak_fraction
// > 0 the stage stops sooner, once the stress has fallen below that fraction of its peak, the
// strain is post_peak_strain times the peak's and post_peak_broken of the bonds have broken: a
// run whose readings are all taken at the peak (the strength, its strain, the bonds broken by
// then) ends with the same bits of them as one run to final_strain, if no higher peak follows.
// The two guards are for what a small compact does (141 runs of 300 particles, docs/accuracy-
// cost.md): the punch's first touch breaks a bond and lets go, or a jagged maximum rises again.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "integrate/engine.hpp"
#include "stages/simulation.hpp"

namespace dem {
namespace {

class Compress final : public Stage {
 public:
  using Stage::Stage;

  void begin(StageContext& c) const override {
    System& sys = c.sys();
    c.lower_punch_onto_bed();
    sys.walls.top_vz = -spec().velocity;
    c.set_strain_reference(sys.walls.top_z - sys.walls.bottom_z, c.die_area());
    Real& radius = c.run().compact_radius;
    for (std::size_t k = 0; k < sys.p.size(); ++k)
      radius = std::max(radius, std::hypot(sys.p.x[k].x(), sys.p.x[k].y()) + sys.p.r[k]);
    // the punch now rests on the highest particle: the loads of the previous position are stale
    sys.loads.top = 0;
    sys.loads.n_top = 0;
  }

  std::vector<Real> snapshot_targets() const override { return spec().snapshot_strains; }

  StepCheck after_step(StageContext& c, long) const override {
    StageRun& r = c.run();
    const Real e = c.loaded_step(spec().name);
    StepCheck k;
    if (e >= spec().final_strain) {
      k.stop = "final_strain";
    } else if (spec().post_peak_fraction > 0 && r.peak_stress > 0 &&
               e >= spec().post_peak_strain * r.peak_strain) {
      const BondSet* b = c.engine().bonds();
      const Real sigma = c.sys().loads.top / c.strain_area();
      if (b && sigma < spec().post_peak_fraction * r.peak_stress) {
        const std::size_t broken = b->breaks().size() - r.breaks0, made = b->size() - r.breaks0;
        if (broken > 0 && Real(broken) >= spec().post_peak_broken * Real(made)) k.stop = "post_peak";
      }
    }
    k.progress = e / spec().final_strain;
    return k;
  }

  void record(StageContext& c, StageRecord& r) const override {
    const StageRun& run = c.run();
    const Real h0 = c.strain_height();
    r.num_attrs["initial_height"] = h0;
    r.num_attrs["cross_section"] = c.strain_area();
    // the free compact is wider than the die it was pressed in (radial spring-back): its outer
    // radius at the start, for a stress on the compact's own section (area ratio die/compact)
    r.num_attrs["compact_radius"] = run.compact_radius;
    r.num_attrs["cross_section_compact"] = kPi * run.compact_radius * run.compact_radius;
    r.num_attrs["final_strain"] = spec().final_strain;
    r.num_attrs["post_peak_fraction"] = spec().post_peak_fraction;
    r.num_attrs["post_peak_strain"] = spec().post_peak_strain;
    r.num_attrs["post_peak_broken"] = spec().post_peak_broken;
    r.num_attrs["strain_reached"] = c.strain();
    r.num_attrs["strength"] = run.peak_stress;
    r.num_attrs["strain_at_peak"] = run.peak_strain;
    r.num_attrs["strain_rate"] = spec().velocity / h0;
    r.str_attrs["stress_definition"] = "punch force / (pi D^2/4), D the die diameter";
    r.str_attrs["strain_definition"] = "punch displacement / compact height at the start";
  }

  std::string summary(const StageRecord& r) const override {
    const auto attr = [&](const char* k) { return r.num_attrs.count(k) ? r.num_attrs.at(k) : 0.0; };
    return fmt::format("  {} {} steps ({}, strength {:.4g} MPa at strain {:.4f}, {:.0f} bonds "
                       "broken in tension, {:.0f} in shear)",
                       r.name, static_cast<long>(r.num_attrs.at("steps")),
                       r.str_attrs.at("stop_reason"), r.num_attrs.at("strength") / 1e6,
                       r.num_attrs.at("strain_at_peak"), attr("bonds_broken_tension"),
                       attr("bonds_broken_shear"));
  }
};

}  // namespace

std::unique_ptr<Stage> make_compress(const StageSpec& s) { return std::make_unique<Compress>(s); }

}  // namespace dem
