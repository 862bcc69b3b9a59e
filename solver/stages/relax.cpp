// relax: the die wall removed (remove_die, for good); the free compact relaxes for a number of
// steps with local damping.
#include "stages/simulation.hpp"

namespace dem {
namespace {

class Relax final : public Stage {
 public:
  using Stage::Stage;
  Real local_damping() const override { return spec().local_damping; }

  void begin(StageContext& c) const override {
    if (spec().remove_die) c.sys().walls.active[Walls::kDie] = false;
  }

  StepCheck after_step(StageContext&, long ks) const override {
    StepCheck k;
    if (ks >= spec().steps) k.stop = "steps";
    k.progress = double(ks) / spec().steps;
    return k;
  }

  void record(StageContext& c, StageRecord& r) const override {
    r.num_attrs["local_damping"] = spec().local_damping;
    r.num_attrs["relax_steps"] = double(spec().steps);
    r.num_attrs["relax_time_s"] = c.sys().time - c.run().t0;
    r.num_attrs["die_removed"] = spec().remove_die ? 1 : 0;
  }
};

}  // namespace

std::unique_ptr<Stage> make_relax(const StageSpec& s) { return std::make_unique<Relax>(s); }

}  // namespace dem
