// compact: the upper punch moves down at a constant velocity until a target packing or
// punch pressure; snapshots at the packings asked for.
#include <fmt/format.h>

#include "stages/simulation.hpp"

namespace dem {
namespace {

class Compact final : public Stage {
 public:
  using Stage::Stage;

  void begin(StageContext& c) const override {
    // after a fill the punch is still at the generated bed's height
    if (c.previous() && c.previous()->leaves_loose_bed()) c.lower_punch_onto_bed();
    c.sys().walls.top_vz = -spec().velocity;
  }

  std::vector<Real> snapshot_targets() const override { return spec().snapshot_packings; }

  StepCheck after_step(StageContext& c, long) const override {
    std::vector<Real>& pending = c.run().pending;
    const Real phi = c.packing();
    while (!pending.empty() && phi >= pending.front()) {
      c.snapshot(fmt::format("{}_{:.3f}", spec().name, pending.front()));
      pending.erase(pending.begin());
    }
    StepCheck k;
    if (spec().target_packing > 0 && phi >= spec().target_packing) k.stop = "target_packing";
    if (spec().target_pressure > 0 && c.sys().loads.top / c.die_area() >= spec().target_pressure)
      k.stop = "target_pressure";
    k.progress = spec().target_packing > 0 ? phi / spec().target_packing : 0;
    return k;
  }
};

}  // namespace

std::unique_ptr<Stage> make_compact(const StageSpec& s) { return std::make_unique<Compact>(s); }

}  // namespace dem
