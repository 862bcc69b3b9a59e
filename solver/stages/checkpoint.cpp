// Checkpoints, resume, saved states (--save-state / --start-from) and stop signals.
#include <unistd.h>

#include <array>
#include <csignal>
#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/interrupt.hpp"
#include "io/h5.hpp"
#include "revision.hpp"
#include "stages/clock.hpp"
#include "stages/simulation.hpp"

namespace dem {

using stage_clock::iso_now;
using stage_clock::now_s;
using stage_clock::process_cpu_s;

namespace {
constexpr const char* kCheckpointFormat = "dem checkpoint 1";

template <class A>
void io_record(A& a, StageRecord& r) {
  a.io(r.name); a.io(r.type); a.io(r.ts.names); a.io(r.ts.cols); a.io(r.num_attrs); a.io(r.str_attrs);
}
template <class A>
void io_record(A& a, SnapshotRecord& s) {
  a.io(s.label); a.io(s.stage); a.io(s.attrs); a.io(s.id); a.io(s.x); a.io(s.v); a.io(s.w); a.io(s.f);
  a.io(s.r); a.io(s.contacts); a.io(s.has_bonds); a.io(s.bonds); a.io(s.broken);
}
template <class A, class T>
void io_records(A& a, std::vector<T>& v) {
  std::uint64_t n = v.size();
  a.io(n);
  if constexpr (A::kLoading) v.assign(n, T{});
  for (auto& x : v) io_record(a, x);
}
template <class A>
void io_particles(A& a, Particles& p) {
  a.io(p.id); a.io(p.x); a.io(p.v); a.io(p.w); a.io(p.f); a.io(p.t); a.io(p.r); a.io(p.m);
  a.io(p.inv_m); a.io(p.inv_I);
}

/// CRC-32 (the zlib polynomial) of the checkpoint state: a damaged file is refused.
std::uint32_t crc32(const std::string& b) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char ch : b) c = table[(c ^ ch) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string build_id() {
  return fmt::format("{} {} {} [{}]", DEM_VERSION, DEM_GIT_REVISION, DEM_COMPILER, DEM_FLAGS);
}
}  // namespace

template <class A>
void Simulation::state(A& a, RunRecord& rec) {
  io_particles(a, sys_.p);
  a.io(sys_.particle); a.io(sys_.walls); a.io(sys_.loads); a.io(sys_.gravity); a.io(sys_.time);
  a.io(sys_.step); a.io(sys_.mass_scaling); a.io(sys_.local_damping);
  a.io(volume_); a.io(reach_); a.io(d_mean_); a.io(primed_); a.io(h0_); a.io(area0_);
  a.io(started_); a.io(wall_prior_); a.io(cpu_prior_); a.io(resumes_);
  a.io(started_from_); a.io(started_from_sha_); a.io(started_from_scene_); a.io(stages_inherited_);
  a.io(stage_steps_inherited_);
  StageRun& c = cur_;
  a.io(c.index); a.io(c.begun); io_record(a, c.r); a.io(c.dt);
  a.io(c.cs.rayleigh); a.io(c.cs.contact); a.io(c.cs.bond); a.io(c.cs.dt_crit); a.io(c.cs.limiting);
  a.io(c.pending); a.io(c.t0); a.io(c.steps0); a.io(c.settled); a.io(c.peak_stress);
  a.io(c.peak_strain); a.io(c.breaks0); a.io(c.compact_radius); a.io(c.t_fall); a.io(c.ke_ref);
  a.io(c.stop); a.io(c.wall_before); a.io(c.times_before);
  a.io(rec.str_attrs); a.io(rec.num_attrs);
  io_records(a, rec.stages);
  io_records(a, rec.snapshots);
  a.io(rec.bonds.present); a.io(rec.bonds.num_attrs); a.io(rec.bonds.str_attrs);
  a.io(rec.bonds.breaks); a.io(rec.bonds.strain);
}

void Simulation::maybe_checkpoint(RunRecord& rec) {
  if (opt_.checkpoint_path.empty()) return;
  const long since = sys_.step - last_ckpt_step_;
  bool due = scene_.checkpoint_every_steps > 0 && since >= scene_.checkpoint_every_steps;
  if (!due && scene_.checkpoint_every_seconds > 0 && since % 64 == 0)
    due = now_s() - last_ckpt_wall_ >= scene_.checkpoint_every_seconds;
  if (due) write_checkpoint(rec);
}

void Simulation::write_checkpoint(RunRecord& rec) {
  namespace fs = std::filesystem;
  const double t = now_s();
  // this stage's wall time so far goes into the state
  const double wall_stage = cur_.wall_before, wall_run = wall_prior_, cpu_run = cpu_prior_;
  const std::vector<double> times_stage = cur_.times_before;
  // a stage not begun (the state saved at the end of a run, --save-state) has spent nothing yet:
  // the time since the clock's last restart belongs to the stage before it
  if (cur_.begun) {
    cur_.wall_before += t - stage_wall_start_;
    cur_.times_before = stage_times();
  }
  wall_prior_ += t - wall_start_;
  cpu_prior_ += process_cpu_s();
  ArchiveOut a;
  state(a, rec);
  engine_->save(a);
  cur_.wall_before = wall_stage;
  wall_prior_ = wall_run;
  cpu_prior_ = cpu_run;
  cur_.times_before = times_stage;
  struct AddTime {
    double& acc;
    double t0;
    ~AddTime() { acc += now_s() - t0; }
  } add_time{checkpoint_s_, t};
  const fs::path target(opt_.checkpoint_path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path tmp = target.parent_path() /
                       fmt::format(".{}.tmp-{}", target.filename().string(), static_cast<long>(getpid()));
  try {
    {
      h5::Handle f = h5::create_file(tmp.string());
      h5::attr(f.id(), "format", kCheckpointFormat);
      h5::attr(f.id(), "solver_build", build_id());
      h5::attr(f.id(), "scene", scene_.text);
      h5::attr(f.id(), "stage", cur_.index < scene_.stages.size() ? scene_.stages[cur_.index].name
                                                                   : std::string("(all done)"));
      h5::attr(f.id(), "stages_done", double(cur_.index));
      h5::attr(f.id(), "step", double(sys_.step));
      h5::attr(f.id(), "time", sys_.time);
      h5::attr(f.id(), "written", iso_now());
      h5::attr(f.id(), "state_bytes", double(a.bytes().size()));
      h5::attr(f.id(), "state_crc32", fmt::format("{:08x}", crc32(a.bytes())));
      h5::write_bytes(f.id(), "state", a.bytes());
    }
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  last_ckpt_step_ = sys_.step;
  last_ckpt_wall_ = now_s();
  ++checkpoints_written_;
}

namespace {
/// The scene as far as a saved state fixes it: everything but the bonds, checkpoint and output
/// sections, with the first `stages` stages. Emitted YAML of the parsed node, so that formatting
/// and comments do not matter.
std::string scene_prefix(const std::string& text, std::size_t stages) {
  YAML::Node n = YAML::Load(text);
  YAML::Node out;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (key == "bonds" || key == "checkpoint" || key == "output" || key == "stages") continue;
    out[key] = it->second;
  }
  YAML::Node st = n["stages"];
  for (std::size_t k = 0; k < stages && st && k < st.size(); ++k) out["stages"].push_back(st[k]);
  YAML::Emitter e;
  e << out;
  return e.c_str();
}

/// Stage `k` of a scene as far as an open state fixes it: every key but target_packing.
std::string stage_but_target(const std::string& text, std::size_t k) {
  YAML::Node st = YAML::Load(text)["stages"][k];
  YAML::Node out;
  for (auto it = st.begin(); it != st.end(); ++it)
    if (it->first.as<std::string>() != "target_packing") out[it->first] = it->second;
  YAML::Emitter e;
  e << out;
  return e.c_str();
}
}  // namespace

void Simulation::check_open_state(const std::string& path) const {
  const std::size_t k = cur_.index;
  const Scene saved = parse_scene(saved_scene_, path);
  const StageSpec& was = saved.stages.at(k);
  if (was.type != "compact" || cur_.stop != "target_packing")
    throw CheckpointError(fmt::format(
        "{}: not a state saved at the end of a run (--save-state), nor at a compaction's "
        "target_packing (--save-state-open): a mid-run checkpoint resumes only its own run "
        "(--resume)", path));
  const auto refuse = [&](const std::string& why) {
    throw CheckpointError(fmt::format(
        "{}: the state stopped its compaction (stage {}, {}) at target_packing {:g}; {} {}", path,
        k + 1, was.name, was.target_packing, scene_.source, why));
  };
  if (k >= scene_.stages.size() || scene_.stages[k].type != "compact")
    refuse(fmt::format("has no compact stage there to continue it (stage {} is {})", k + 1,
                       k < scene_.stages.size() ? scene_.stages[k].type : "none"));
  if (scene_prefix(saved_scene_, k) != scene_prefix(scene_.text, k) ||
      stage_but_target(saved_scene_, k) != stage_but_target(scene_.text, k))
    refuse(fmt::format("differs in its physics, its first {} stages or its compaction (only "
                       "target_packing, the later stages and the bonds, checkpoint and output "
                       "settings may differ)", k));
  if (scene_.stages[k].target_packing < was.target_packing)
    refuse(fmt::format("compacts to target_packing {:g}, which its run passed earlier: start "
                       "from the fill, or from a compaction to at most {:g}",
                       scene_.stages[k].target_packing, scene_.stages[k].target_packing));
  if (saved.output_every != scene_.output_every)
    refuse(fmt::format("samples every {} steps, the state's run every {}: the compaction's time "
                       "series would change its interval (output.every)",
                       scene_.output_every, saved.output_every));
}

void Simulation::start_from(const std::string& path) {
  resume(path, true);
  const std::size_t done = cur_.index;
  if (cur_.begun) check_open_state(path);
  if (!cur_.begun && done == 0)
    throw CheckpointError(fmt::format("{}: not a state saved at the end of a run (--save-state)", path));
  if (done >= scene_.stages.size())
    throw CheckpointError(fmt::format("{}: the saved run did all {} stages of {}; nothing is left to run",
                                      path, done, scene_.source));
  if (scene_prefix(saved_scene_, done) != scene_prefix(scene_.text, done))
    throw CheckpointError(fmt::format(
        "{}: the state comes from a scene whose first {} stages or physics differ from {} (only "
        "bonds, checkpoint and output settings and the later stages may differ)",
        path, done, scene_.source));
  for (std::size_t k = 0; k < done; ++k)
    if (stages_[k]->makes_bonds())
      throw CheckpointError(fmt::format("{}: the saved run made its bonds already", path));
  started_from_ = path;
  started_from_sha_ = saved_scene_sha_;
  started_from_scene_ = saved_scene_;
  stages_inherited_ = static_cast<long>(done);
  continue_open_ = cur_.begun;
  stage_steps_inherited_ = cur_.begun ? sys_.step - cur_.steps0 : 0;
  resumes_ = 0;
  resumed_from_.clear();
}

void Simulation::save_state(const std::string& path) {
  const std::string keep = opt_.checkpoint_path;
  opt_.checkpoint_path = path;
  write_checkpoint(rec_);
  opt_.checkpoint_path = keep;
}

void Simulation::resume(const std::string& path, bool continuation) {
  std::string bytes, crc, scene_text, build, stage;
  {
    H5E_auto2_t func;
    void* data;
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    try {
      h5::Handle f = h5::open_file(path);
      if (h5::read_string_attr(f.id(), "format") != kCheckpointFormat)
        throw CheckpointError("not a checkpoint of this solver");
      build = h5::read_string_attr(f.id(), "solver_build");
      scene_text = h5::read_string_attr(f.id(), "scene");
      stage = h5::read_string_attr(f.id(), "stage");
      crc = h5::read_string_attr(f.id(), "state_crc32");
      bytes = h5::read_bytes(f.id(), "state");
    } catch (const CheckpointError& e) {
      H5Eset_auto2(H5E_DEFAULT, func, data);
      throw CheckpointError(fmt::format("{}: {}", path, e.what()));
    } catch (const std::exception& e) {
      H5Eset_auto2(H5E_DEFAULT, func, data);
      throw CheckpointError(fmt::format("{}: unreadable checkpoint (corrupt or truncated): {}",
                                        path, e.what()));
    }
    H5Eset_auto2(H5E_DEFAULT, func, data);
  }
  if (build != build_id())
    throw CheckpointError(fmt::format("{}: written by another solver build ({}); this one is {}. "
                                      "Rerun from the scene, or resume with the solver that wrote it",
                                      path, build, build_id()));
  if (!continuation && scene_text != scene_.text)
    throw CheckpointError(fmt::format("{}: made from another scene (the scene text differs from {}); "
                                      "remove the checkpoint to start over", path, scene_.source));
  if (fmt::format("{:08x}", crc32(bytes)) != crc)
    throw CheckpointError(fmt::format("{}: corrupt checkpoint (state checksum mismatch)", path));
  saved_scene_ = scene_text;
  ArchiveIn a(bytes);
  state(a, rec_);
  engine_->load(a, scene_.bond);
  if (!a.done()) throw CheckpointError(fmt::format("{}: checkpoint state has trailing bytes", path));
  ++resumes_;
  resumed_from_ = path;
  resumed_at_step_ = sys_.step;
  resumed_stage_ = stage;
  last_ckpt_step_ = sys_.step;
}


void Simulation::stop_on_signal(RunRecord& rec) {
  const int sig = g_stop_signal.load(std::memory_order_relaxed);
  const std::string where = fmt::format("signal {} at step {} (stage {}, t = {:.6g} s)", sig,
                                        sys_.step, scene_.stages[cur_.index].name, sys_.time);
  if (opt_.checkpoint_path.empty())
    throw Interrupted(sig, fmt::format("stopped by {}; no checkpoint (the scene sets no "
                                       "checkpoint.every_*, nor --checkpoint): a rerun starts over",
                                       where));
  write_checkpoint(rec);
  throw Interrupted(sig, fmt::format("stopped by {}; checkpoint written to {}: rerun with --resume "
                                     "to go on from there",
                                     where, opt_.checkpoint_path));
}

namespace {
extern "C" void on_stop_signal(int sig) { g_stop_signal.store(sig, std::memory_order_relaxed); }
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // file writes in progress are not cut short
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace dem
