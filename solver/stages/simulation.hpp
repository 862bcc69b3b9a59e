#pragma once
// A run: the scene's stages in sequence on one System and one Engine. The run loop, checkpoints
// and output live here; what a stage does is its class in solver/stages/<type>.cpp (stage.hpp).
#include <functional>
#include <memory>
#include <string>

#include "integrate/engine.hpp"
#include "integrate/time_step.hpp"
#include "io/run_record.hpp"
#include "scene/scene.hpp"
#include "stages/stage.hpp"

namespace dem {

struct RunOptions {
  int threads = 1;
  bool progress = false;  // progress line on stderr
  std::string command_line;
  std::string checkpoint_path;  // empty: no checkpoints
  std::string save_state;       // write the end state here (for another run's start_from)
  // save_state at the last stage's stop, before the stage ends: a compact stage stopped at its
  // target_packing, which a run compacting further continues (start_from) as well as one that
  // unloads from there
  bool save_state_open = false;
};

/// The progress of the current stage: enough to continue it after a restart. Checkpoints save
/// every field in this order (Simulation::state); the stages keep their state between steps here.
struct StageRun {
  std::size_t index = 0;  // into Scene::stages
  bool begun = false;
  StageRecord r;
  Real dt = 0;
  CriticalStep cs;
  std::vector<Real> pending;  // snapshot packings or strains still to come (Stage::snapshot_targets)
  Real t0 = 0;
  long steps0 = 0;
  bool settled = false;                       // fill
  Real peak_stress = -1e300, peak_strain = 0;  // compress
  std::size_t breaks0 = 0;                     // bond breaks before this stage
  Real compact_radius = 0;                     // compress
  Real t_fall = 0, ke_ref = 0;                 // fill
  std::string stop = "steps";
  double wall_before = 0;  // wall time of this stage before the last restart [s]
  // per-kernel wall time of this stage before the last restart [s], in kStageTimeNames order
  std::vector<double> times_before;
};

/// Where a stage's wall time goes: stage attributes time_<name>_s; "other" is the rest
/// (stage logic, stop criteria, progress line).
inline const std::vector<std::string> kStageTimeNames = {
    "neighbor", "pairs", "walls", "integrate", "bonds", "observe", "snapshot", "checkpoint"};

class Simulation {
 public:
  explicit Simulation(Scene scene, RunOptions opt = {});
  ~Simulation();

  /// Runs every stage (or the rest of them after resume()); the record holds the time
  /// series and snapshots.
  RunRecord run();
  /// The threads the run takes: the requested count, fewer where the scene has too few particles
  /// for them to pay (at least kParticlesPerThread = 1,000 per thread).
  int threads_used() const;
  /// Restores the state of a checkpoint written by a run of the same scene and solver build;
  /// throws CheckpointError (with the reason) otherwise.
  void resume(const std::string& checkpoint, bool continuation = false);
  /// Continues from a state saved at the end of another run (save_state) whose scene has the
  /// same physics and the same first stages; this scene's further stages (and bonds) follow.
  /// A state saved open (RunOptions::save_state_open) is continued in its compact stage: this
  /// scene's compaction may differ only in a target_packing at least the saved one.
  void start_from(const std::string& state);
  /// Writes the whole state now (RunOptions::save_state: at the end of run(), for start_from).
  void save_state(const std::string& path);
  long checkpoints_written() const { return checkpoints_written_; }
  /// The scene's stages, in order (make_stage of each StageSpec).
  const std::vector<std::unique_ptr<Stage>>& stages() const { return stages_; }
  /// Each stage's part of `dem run`'s summary line, from the run's record.
  std::string summary(const RunRecord& rec) const;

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
  friend class StageContext;
  bool begin_stage(const Stage& stage, RunRecord& rec);  // false: no steps (Stage::takes_steps)
  void loop_stage(const Stage& stage, RunRecord& rec);
  void end_stage(const Stage& stage, RunRecord& rec);
  /// start_from of an open state: the stage's stop condition at the step it was saved, as a run
  /// of this scene checks it there. true: the stage ends here.
  bool stops_where_saved(const Stage& stage, RunRecord& rec);
  /// start_from of an open state: that it continues this scene's compaction (CheckpointError).
  void check_open_state(const std::string& path) const;
  void maybe_checkpoint(RunRecord& rec);
  void write_checkpoint(RunRecord& rec);
  /// A stop signal arrived: checkpoint (where the run has a path for one) and throw Interrupted.
  [[noreturn]] void stop_on_signal(RunRecord& rec);
  template <class A>
  void state(A& a, RunRecord& rec);
  void sample(StageRecord& r, const Observables& o);
  std::vector<std::string> columns() const;
  Real strain() const;
  void snapshot(const std::string& label, const std::string& stage, RunRecord& rec);
  Real packing() const;
  Real die_area() const;
  void progress(const StageSpec& st, double frac_done, bool force);

  Scene scene_;
  std::vector<std::unique_ptr<Stage>> stages_;  // one per scene_.stages
  RunOptions opt_;
  System sys_;
  InteractionSpec pp_, pw_;
  std::unique_ptr<EngineBase> engine_;
  Real volume_ = 0;
  Real reach_ = 0;  // neighbour reach beyond contact (rupture gap of the largest bridge) [m]
  Real d_mean_ = 0;
  bool primed_ = false;
  double wall_start_ = 0, last_progress_ = 0, stage_wall_start_ = 0;
  // per-kernel timing of the current stage since its (re)start
  KernelTimes kernels_start_;
  double snapshot_s_ = 0, checkpoint_s_ = 0;
  void restart_stage_clock();
  std::vector<double> stage_times() const;
  double stage_wall_s() const;  // since the stage's clock last (re)started
  long stage_step0_ = 0;
  // strain reference (StageContext::set_strain_reference; unconfined compression): compact
  // height and cross-section when it starts (0 = none yet)
  Real h0_ = 0, area0_ = 0;
  StageRun cur_;
  RunRecord rec_;
  std::string started_;
  double wall_prior_ = 0;  // wall time of the run before the last restart [s]
  // CPU time of the processes before this one: earlier runs of a resumed run, and the runs whose
  // saved states it continues (--start-from), every thread [s]
  double cpu_prior_ = 0;
  long resumes_ = 0, checkpoints_written_ = 0, last_ckpt_step_ = 0, resumed_at_step_ = 0;
  double last_ckpt_wall_ = 0;
  std::string resumed_from_, resumed_stage_;
  std::string saved_scene_, saved_scene_sha_, started_from_, started_from_sha_;
  // the scene of the state this run continues, and how many of its stages that state had done
  std::string started_from_scene_;
  long stages_inherited_ = 0;
  // an open state continued (start_from): its stage's stop is checked before the first step;
  // the steps of that stage the state had taken
  bool continue_open_ = false;
  long stage_steps_inherited_ = 0;
};

}  // namespace dem
