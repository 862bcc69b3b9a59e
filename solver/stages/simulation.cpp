// The run loop: the scene's stages in sequence, whatever their type (solver/stages/<type>.cpp
// says what each does), with the timing and provenance of the run.
#include "stages/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

#include "contact/law_select.hpp"
#include "core/interrupt.hpp"
#include "revision.hpp"
#include "stages/clock.hpp"

namespace dem {

using stage_clock::iso_now;
using stage_clock::now_s;
using stage_clock::process_cpu_s;

Simulation::Simulation(Scene scene, RunOptions opt) : scene_(std::move(scene)), opt_(opt) {
  sys_.particle = scene_.particle;
  pp_ = mix(scene_.particle, scene_.particle, scene_.mu_pp, scene_.restitution);
  pw_ = scene_.wall_rigid ? mix_rigid(scene_.particle, scene_.mu_pw, scene_.restitution)
                          : mix(scene_.particle, scene_.wall, scene_.mu_pw, scene_.restitution);
  for (InteractionSpec* sp : {&pp_, &pw_}) {
    sp->yield_pressure = scene_.yield_pressure;
    sp->mu_roll = scene_.mu_roll;
    sp->roll_stiffness = scene_.rolling_stiffness;
    sp->roll_step_cap = scene_.rolling == "constant_torque" && scene_.rolling_regularisation == "step_cap";
    sp->gamma_cos = scene_.surface_tension * std::cos(scene_.contact_angle);
    sp->contact_angle = scene_.contact_angle;
    sp->liquid_fraction = scene_.liquid_content;
    sp->s_min = scene_.s_min;
    sp->exact_wall_bridge = scene_.exact_wall_bridge;
  }
  pw_.wall = true;
  LawChoice lc;
  lc.normal = scene_.normal;
  lc.tangential = scene_.tangential;
  lc.rolling = scene_.rolling;
  lc.bridge = scene_.capillary == "off" ? "off" : "pendular";
  Real reach = 0;
  if (lc.bridge != "off")
    reach = CapillaryPendular::reach(CapillaryPendular::Params::make(pp_),
                                     CapillaryPendular::Params::make(pw_), 0.5 * scene_.d_max);
  reach_ = reach;
  engine_ = make_engine(lc, pp_, pw_, scene_.skin, reach);
  sys_.walls.die_radius = 0.5 * scene_.die_diameter;
  sys_.gravity = Vec3(0, 0, 0.0 - scene_.gravity);  // +0 without gravity, never -0 (gather_one)
  if (!scene_.from_file.empty()) load_file(scene_.from_file);
  for (const StageSpec& st : scene_.stages) stages_.push_back(make_stage(st));
}

Simulation::~Simulation() = default;

Real Simulation::die_area() const { return kPi * sys_.walls.die_radius * sys_.walls.die_radius; }

Real Simulation::packing() const {
  // Sum of whole sphere volumes over the punch-to-punch cylinder: contact
  // overlaps are counted twice, which at the overlaps of a compaction (< 5 % of
  // R*) changes the packing fraction by less than 0.1 %.
  const Real gap = sys_.walls.top_z - sys_.walls.bottom_z;
  return gap > 0 ? volume_ / (die_area() * gap) : 0.0;
}

CriticalStep Simulation::critical(Real s) const {
  CriticalStep c = critical_step(scene_.particle, 0.5 * scene_.d_min, 0.5 * scene_.d_max, s, pp_,
                                 pw_, scene_.max_overlap_ratio, scene_.tangential != "off");
  if (const BondSet* b = engine_->bonds()) {
    // the bonds' own modes, with the masses of the current stage (scaled by s)
    Particles q = sys_.p;
    q.set_mass(scene_.particle.density, s);
    const BondStep bs = b->critical_step(q);
    c.bond = bs.dt;
    if (bs.dt > 0 && bs.dt < c.dt_crit) {
      c.dt_crit = bs.dt;
      c.limiting = "sqrt(m/k) of the stiffest bond mode (" + bs.mode + ")";
    }
  }
  return c;
}

Real Simulation::dt_for(Real s) const { return scene_.dt_fraction * critical(s).dt_crit; }


void Simulation::restart_stage_clock() {
  stage_wall_start_ = now_s();
  kernels_start_ = engine_->times();
  snapshot_s_ = checkpoint_s_ = 0;
}

std::vector<double> Simulation::stage_times() const {
  const KernelTimes& k = engine_->times();
  const KernelTimes& s = kernels_start_;
  std::vector<double> t = {k.neighbor - s.neighbor,         k.pairs - s.pairs,
                           k.gather_walls - s.gather_walls, k.integrate - s.integrate,
                           k.bonds - s.bonds,               k.observe - s.observe,
                           snapshot_s_,                     checkpoint_s_};
  for (std::size_t i = 0; i < t.size() && i < cur_.times_before.size(); ++i)
    t[i] += cur_.times_before[i];
  return t;
}


void Simulation::progress(const StageSpec& st, double frac, bool force) {
  if (!opt_.progress) return;
  const double t = now_s();
  if (!force && t - last_progress_ < scene_.progress_seconds) return;
  last_progress_ = t;
  const double el = t - stage_wall_start_;
  const double sps = el > 0 ? (sys_.step - stage_step0_) / el : 0;
  std::string eta = "--";
  if (frac > 1e-3 && frac <= 1) eta = fmt::format("{:.0f} s", el * (1 - frac) / frac);
  std::fprintf(stderr,
               "\r[%s] step %ld  t=%.4g s  packing=%.4f  p_top=%.4g MPa  %.3g steps/s  left %s   ",
               st.name.c_str(), sys_.step, sys_.time, packing(), sys_.loads.top / die_area() / 1e6,
               sps, eta.c_str());
  if (force) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}


double Simulation::stage_wall_s() const { return now_s() - stage_wall_start_; }

bool Simulation::begin_stage(const Stage& stage, RunRecord& rec) {
  const StageSpec& st = stage.spec();
  StageRun& c = cur_;
  c.begun = true;
  StageRecord& r = c.r;
  r = StageRecord{};
  r.name = st.name;
  r.type = st.type;
  restart_stage_clock();
  stage_step0_ = sys_.step;
  c.breaks0 = engine_->bonds() ? engine_->bonds()->breaks().size() : 0;

  const Real s = stage.mass_scaling(sys_.mass_scaling);
  if (s != sys_.mass_scaling) {
    // Mass scaling by s is the unscaled motion in a time stretched by sqrt(s):
    // carry the velocities over in that time, v' = v sqrt(s_old/s_new).
    const Real f = std::sqrt(sys_.mass_scaling / s);
    for (std::size_t k = 0; k < sys_.p.size(); ++k) {
      sys_.p.v[k] *= f;
      sys_.p.w[k] *= f;
    }
  }
  sys_.mass_scaling = s;
  sys_.p.set_mass(scene_.particle.density, s);
  engine_->masses_changed(sys_);
  sys_.local_damping = stage.local_damping();
  sys_.gravity = Vec3(0, 0, 0.0 - scene_.gravity * stage.gravity_scale());
  sys_.walls.top_vz = 0;
  StageContext ctx(*this, rec);
  stage.begin(ctx);
  if (!stage.takes_steps()) return false;

  r.ts = Series(columns());
  c.cs = critical(s);
  c.dt = (st.dt_fraction > 0 ? st.dt_fraction : scene_.dt_fraction) * c.cs.dt_crit;
  if (!primed_) {
    engine_->prime(sys_, c.dt);
    primed_ = true;
  }
  sample(r, engine_->observe(sys_));
  c.pending = stage.snapshot_targets();
  std::sort(c.pending.begin(), c.pending.end());
  c.t0 = sys_.time;
  c.steps0 = sys_.step;
  stage.started(ctx);
  return true;
}

/// The stage's steps until its stop condition, from wherever cur_ stands (a fresh stage or
/// one restored from a checkpoint).
void Simulation::loop_stage(const Stage& stage, RunRecord& rec) {
  const StageSpec& st = stage.spec();
  StageRun& c = cur_;
  const Real dt = c.dt;
  const long every = scene_.output_every;
  StageContext ctx(*this, rec);
  for (;;) {
    engine_->step(sys_, dt);
    const long ks = sys_.step - c.steps0;
    const StepCheck k = stage.after_step(ctx, ks);
    progress(st, k.progress, false);
    bool done = k.stop != nullptr;
    if (done) c.stop = k.stop;
    if (!done && st.max_steps > 0 && ks >= st.max_steps) {
      done = true;
      c.stop = "max_steps";
    }
    if (!k.sampled && (done || ks % every == 0)) sample(c.r, engine_->observe(sys_));
    if (done) break;
    maybe_checkpoint(rec);
    if (g_stop_signal.load(std::memory_order_relaxed) != 0) stop_on_signal(rec);
  }
}

void Simulation::end_stage(const Stage& stage, RunRecord& rec) {
  const StageSpec& st = stage.spec();
  StageRun& c = cur_;
  StageRecord& r = c.r;
  Walls& w = sys_.walls;
  const CriticalStep& cs = c.cs;
  const Real dt = c.dt, s = sys_.mass_scaling;
  const long steps0 = c.steps0;
  w.top_vz = 0;
  progress(st, 1, true);
  snapshot(st.name + "_end", st.name, rec);
  const double wall = c.wall_before + (now_s() - stage_wall_start_);
  const std::vector<double> times = stage_times();
  r.num_attrs = {{"dt", dt},
                 {"dt_crit", cs.dt_crit},
                 {"dt_rayleigh", cs.rayleigh},
                 {"dt_contact", cs.contact},
                 {"dt_fraction", st.dt_fraction > 0 ? st.dt_fraction : scene_.dt_fraction},
                 {"mass_scaling", s},
                 {"steps", double(sys_.step - steps0)},
                 {"wall_time_s", wall},
                 {"particle_steps_per_s", wall > 0 ? sys_.p.size() * double(sys_.step - steps0) / wall : 0},
                 {"list_builds", double(engine_->list_builds())},
                 {"punch_velocity", st.velocity}};
  if (cs.bond > 0) r.num_attrs["dt_bond"] = cs.bond;
  double accounted = 0;
  for (std::size_t k = 0; k < kStageTimeNames.size(); ++k) {
    r.num_attrs["time_" + kStageTimeNames[k] + "_s"] = times[k];
    accounted += times[k];
  }
  r.num_attrs["time_other_s"] = std::max(0.0, wall - accounted);
  StageContext ctx(*this, rec);
  stage.record(ctx, r);
  if (const BondSet* b = engine_->bonds()) {
    r.num_attrs["bonds_intact"] = double(b->intact());
    r.num_attrs["bonds_broken_tension"] = double(b->broken(BreakMode::Tension));
    r.num_attrs["bonds_broken_shear"] = double(b->broken(BreakMode::Shear));
    // strain of each break in this stage, against the compact height of the compression
    const auto& br = b->breaks();
    for (std::size_t k = c.breaks0; k < br.size(); ++k) {
      rec.bonds.breaks.push_back(br[k]);
      rec.bonds.strain.push_back(h0_ > 0 ? (h0_ - (br[k].top_z - w.bottom_z)) / h0_ : std::nan(""));
    }
  }
  r.str_attrs["stop_reason"] = c.stop;
  r.str_attrs["dt_limit"] = cs.limiting;
  rec.stages.push_back(std::move(r));
}

bool Simulation::stops_where_saved(const Stage& stage, RunRecord& rec) {
  continue_open_ = false;
  StageRun& c = cur_;
  StageContext ctx(*this, rec);
  const long ks = sys_.step - c.steps0;
  // the snapshots due by this step were taken before the state was saved: after_step only
  // checks the stop here
  const StepCheck k = stage.after_step(ctx, ks);
  if (k.stop != nullptr) {
    c.stop = k.stop;  // this step's row is there: the saved run sampled its stop
    return true;
  }
  // the saved run sampled this step because it stopped there; this one samples it only on the
  // output interval (the same as the saved run's: check_open_state)
  if (ks % scene_.output_every != 0)
    for (auto& col : c.r.ts.cols) col.pop_back();
  c.stop = StageRun{}.stop;
  return false;
}

std::string Simulation::summary(const RunRecord& rec) const {
  std::string out;
  for (std::size_t k = 0; k < rec.stages.size() && k < stages_.size(); ++k)
    out += stages_[k]->summary(rec.stages[k]);
  return out;
}

namespace {
/// Below this many particles per thread a second thread costs more (a fork and a join per loop)
/// than it saves. Whole runs of the paper's physics (fill + compaction; one AMD EPYC Zen 5 core
/// per thread), 1 vs 2 threads: 180 particles 6.8 vs 11.6 s, 600: 4.2 vs 5.6 s, 2,000: 13.9 vs
/// 12.9 s, 5,000: 45.0 vs 33.7 s. The thread count never changes a bit of the result.
/// DEM_PARTICLES_PER_THREAD sets another (0: always the requested count).
long particles_per_thread() {
  const char* env = std::getenv("DEM_PARTICLES_PER_THREAD");
  if (env == nullptr || *env == '\0') return 1000;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (*end != '\0' || v < 0)
    throw std::invalid_argument(fmt::format("DEM_PARTICLES_PER_THREAD = '{}': a whole number >= 0 "
                                            "(0: always the requested threads)", env));
  return v;
}
}  // namespace

int Simulation::threads_used() const {
  const long per = particles_per_thread();
  if (per == 0) return opt_.threads;
  const long n = sys_.p.size() > 0 ? long(sys_.p.size()) : scene_.count;
  return int(std::max<long>(1, std::min<long>(opt_.threads, n / per)));
}

RunRecord Simulation::run() {
  wall_start_ = now_s();
  last_ckpt_wall_ = wall_start_;
  if (started_.empty()) started_ = iso_now();
  omp_set_num_threads(threads_used());
  RunRecord& rec = rec_;
  // the last stage's stop, before it ends: where an open state is saved
  auto finish = [&](const Stage& stage) {
    if (opt_.save_state_open && cur_.index + 1 == scene_.stages.size()) save_state(opt_.save_state);
    end_stage(stage, rec);
  };
  while (cur_.index < scene_.stages.size()) {
    const Stage& stage = *stages_[cur_.index];
    if (!cur_.begun) {
      restart_stage_clock();
      StageContext ctx(*this, rec);
      stage.prepare(ctx);
      if (begin_stage(stage, rec)) {
        loop_stage(stage, rec);
        finish(stage);
      }
    } else {  // restored in the middle of this stage
      restart_stage_clock();
      stage_step0_ = sys_.step;
      if (!(continue_open_ && stops_where_saved(stage, rec))) loop_stage(stage, rec);
      finish(stage);
    }
    const std::size_t next = cur_.index + 1;
    cur_ = StageRun{};
    cur_.index = next;
  }
  if (!opt_.save_state.empty() && !opt_.save_state_open) save_state(opt_.save_state);
  const double wall = wall_prior_ + (now_s() - wall_start_);
  rec.str_attrs = {{"scene", scene_.text},
                   {"scene_file", scene_.source},
                   {"git_revision", DEM_GIT_REVISION},
                   {"solver_version", DEM_VERSION},
                   {"compiler", DEM_COMPILER},
                   {"compile_flags", DEM_FLAGS},
                   {"simd_target", simd::name(simd::active())},
                   {"contact_law", engine_->law_name()},
                   {"command_line", opt_.command_line},
                   {"started", started_},
                   {"finished", iso_now()},
                   {"packing_definition",
                    "sum of sphere volumes / (pi D^2/4 x punch gap); overlaps not subtracted"}};
  rec.str_attrs["capillary"] = scene_.capillary;
  if (scene_.bonds) rec.str_attrs["bonds"] = "parallel, radius reading " + scene_.bond.radius_reading;
  rec.str_attrs["rolling"] = scene_.rolling;
  rec.num_attrs = {{"threads", double(opt_.threads)},
                   {"threads_used", double(threads_used())},
                   {"neighbor_skin", scene_.skin},
                   {"neighbor_reach", reach_},
                   {"capillary_s_min", scene_.capillary == "off" ? 0.0 : scene_.s_min},
                   {"seed", double(scene_.seed)},
                   {"wall_time_s", wall},
                   {"cpu_time_s", cpu_prior_ + process_cpu_s()},
                   {"particles", double(sys_.p.size())},
                   {"die_diameter", scene_.die_diameter},
                   {"resumed", double(resumes_)},
                   {"checkpoints_written", double(checkpoints_written_)}};
  if (!started_from_.empty()) {
    rec.str_attrs["started_from_state"] = started_from_;
    rec.str_attrs["started_from_scene"] = started_from_scene_;
    rec.num_attrs["stages_inherited"] = double(stages_inherited_);
    if (stage_steps_inherited_ > 0) rec.num_attrs["stage_steps_inherited"] = double(stage_steps_inherited_);
  }
  if (resumes_ > 0) {
    rec.str_attrs["resumed_from"] = resumed_from_;
    rec.str_attrs["resumed_stage"] = resumed_stage_;
    rec.num_attrs["resumed_at_step"] = double(resumed_at_step_);
  }
  return std::move(rec);
}

}  // namespace dem

