// unload: the upper punch moves up until it has left the compact.
#include "stages/simulation.hpp"

namespace dem {
namespace {

class Unload final : public Stage {
 public:
  using Stage::Stage;

  void begin(StageContext& c) const override { c.sys().walls.top_vz = spec().velocity; }

  StepCheck after_step(StageContext& c, long) const override {
    // The punch has left the compact when it no longer pushes on it. With liquid bridges a few
    // particles may stay stuck to the punch face, so "no particle touching" alone would never
    // come.
    StepCheck k;
    if (c.sys().loads.n_top == 0)
      k.stop = "contact_lost";
    else if (c.sys().loads.top <= 0)
      k.stop = "punch_force_zero";
    return k;
  }
};

}  // namespace

std::unique_ptr<Stage> make_unload(const StageSpec& s) { return std::make_unique<Unload>(s); }

}  // namespace dem
