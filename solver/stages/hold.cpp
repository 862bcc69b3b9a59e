// hold: the walls still for a number of steps, at the mass scaling in force.
#include "stages/simulation.hpp"

namespace dem {
namespace {

class Hold final : public Stage {
 public:
  using Stage::Stage;
  Real mass_scaling(Real in_force) const override { return in_force; }

  StepCheck after_step(StageContext&, long ks) const override {
    StepCheck k;
    if (ks >= spec().steps) k.stop = "steps";
    k.progress = double(ks) / spec().steps;
    return k;
  }
};

}  // namespace

std::unique_ptr<Stage> make_hold(const StageSpec& s) { return std::make_unique<Hold>(s); }

}  // namespace dem
