// fill: random non-overlapping particles in the die, then settling under (scaled) gravity with
// local damping until the kinetic energy falls below ke_ratio N m g d, or max_time.
#include <algorithm>
#include <cmath>

#include "integrate/engine.hpp"
#include "stages/simulation.hpp"

namespace dem {
namespace {

class Fill final : public Stage {
 public:
  using Stage::Stage;
  void prepare(StageContext& c) const override { c.generate(spec().packing); }
  Real mass_scaling(Real) const override { return 1.0; }
  Real local_damping() const override { return spec().local_damping; }
  Real gravity_scale() const override { return spec().gravity_scale; }

  void started(StageContext& c) const override {
    // settling is checked only after the free-fall time of the generated bed
    const Walls& w = c.sys().walls;
    const Real g_eff = c.scene().gravity * spec().gravity_scale;
    const Real d = c.d_mean();
    const Real m_mean = c.scene().particle.density * kPi / 6 * d * d * d;
    c.run().t_fall = std::sqrt(2 * (w.top_z - w.bottom_z) / g_eff);
    c.run().ke_ref = spec().ke_ratio * double(c.sys().p.size()) * m_mean * g_eff * d;
  }

  StepCheck after_step(StageContext& c, long ks) const override {
    StageRun& r = c.run();
    const System& sys = c.sys();
    StepCheck k;
    if (ks % c.scene().output_every == 0 && sys.time - r.t0 >= r.t_fall) {
      const Observables o = c.engine().observe(c.sys());
      c.sample(o);
      k.sampled = true;
      if (o.kinetic_energy < r.ke_ref) {
        r.settled = true;
        k.stop = "settled";
      }
    }
    if (!k.stop && sys.time - r.t0 >= spec().max_time) k.stop = "max_time";
    k.progress = std::min(1.0, (sys.time - r.t0) / spec().max_time);
    return k;
  }

  void record(StageContext& c, StageRecord& r) const override {
    r.num_attrs["settled"] = c.run().settled ? 1 : 0;
    r.num_attrs["local_damping"] = spec().local_damping;
    r.num_attrs["gravity_scale"] = spec().gravity_scale;
    r.num_attrs["ke_threshold_J"] = c.run().ke_ref;
  }

  bool leaves_loose_bed() const override { return true; }
};

}  // namespace

std::unique_ptr<Stage> make_fill(const StageSpec& s) { return std::make_unique<Fill>(s); }

}  // namespace dem
