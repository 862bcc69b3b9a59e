#pragma once
// A run: the scene's stages in sequence on one System and one Engine.
#include <functional>
#include <memory>
#include <string>

#include "integrate/engine.hpp"
#include "integrate/time_step.hpp"
#include "io/run_record.hpp"
#include "scene/scene.hpp"

namespace dem {

struct RunOptions {
  int threads = 1;
  bool progress = false;  // progress line on stderr
  std::string command_line;
};

class Simulation {
 public:
  explicit Simulation(Scene scene, RunOptions opt = {});
  ~Simulation();

  /// Runs every stage; the record holds the time series and snapshots.
  RunRecord run();

  System& system() { return sys_; }
  EngineBase& engine() { return *engine_; }
  const Scene& scene() const { return scene_; }
  InteractionSpec pp_spec() const { return pp_; }
  InteractionSpec pw_spec() const { return pw_; }
  CriticalStep critical(Real mass_scaling) const;
  Real reach() const { return reach_; }
  Real dt_for(Real mass_scaling) const;

  /// Random non-overlapping particles in the die up to height `height` (grows if
  /// they do not fit); returns the height used.
  Real generate(Real packing);
  void load_file(const std::string& path);

 private:
  void run_stage(const StageSpec& st, RunRecord& rec);
  void sample(StageRecord& r, const Observables& o);
  std::vector<std::string> columns() const;
  Real strain() const;
  void snapshot(const std::string& label, const std::string& stage, RunRecord& rec);
  Real packing() const;
  Real die_area() const;
  void progress(const StageSpec& st, double frac_done, bool force);

  Scene scene_;
  RunOptions opt_;
  System sys_;
  InteractionSpec pp_, pw_;
  std::unique_ptr<EngineBase> engine_;
  Real volume_ = 0;
  Real reach_ = 0;  // neighbour reach beyond contact (rupture gap of the largest bridge) [m]
  Real d_mean_ = 0;
  bool primed_ = false;
  double wall_start_ = 0, last_progress_ = 0, stage_wall_start_ = 0;
  long stage_step0_ = 0;
  // unconfined compression: compact height and cross-section when it starts (0 = none yet)
  Real h0_ = 0, area0_ = 0;
};

}  // namespace dem
