// dem: scene file in, HDF5 run file out.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "io/manifest.hpp"
#include "io/run_record.hpp"
#include "io/xdmf.hpp"
#include "revision.hpp"
#include "scene/schema.hpp"
#include "core/interrupt.hpp"
#include "simd/dispatch.hpp"
#include "stages/simulation.hpp"

namespace {
/// The SIMD target a run takes (DEM_SIMD honoured) and those this CPU runs.
std::string simd_line() {
  std::string have;
  for (dem::simd::Target t : dem::simd::supported()) have += std::string(have.empty() ? "" : ", ") + dem::simd::name(t);
  std::string run;
  try {
    run = dem::simd::name(dem::simd::active());
  } catch (const std::exception& e) {
    run = std::string("none: ") + e.what();
  }
  return "SIMD target " + run + " (this CPU runs " + have + ")";
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem: a DEM solver for die compaction and unconfined compression of wet iron-ore "
               "compacts (He et al. 2015).\nExit codes: 0 ok, 1 usage or I/O error, 2 invalid "
               "scene, 3 numerical instability, 4 checkpoint refused (another scene or solver build, or damaged),\n"
               "130 / 143 stopped by SIGINT / SIGTERM (checkpoint written where the run has one: --resume goes on)."};
  app.set_version_flag("--version", std::string(DEM_VERSION) + " (" + DEM_GIT_REVISION + ")\n" + simd_line());
  app.require_subcommand(1);

  std::string scene_path, out_path;
  int threads = 1;
  bool quiet = false;
  long long seed = -1;
  auto* run = app.add_subcommand("run", "Run every stage of a scene and write one HDF5 file");
  run->add_option("scene", scene_path, "Scene file (YAML); keys: `dem keys`")->required();
  run->add_option("-o,--output", out_path, "Output HDF5 file")->required();
  run->add_option("-t,--threads", threads,
                  "OpenMP threads, at most: a scene with fewer than 1,000 particles per thread takes "
                  "fewer (DEM_PARTICLES_PER_THREAD sets the number, 0 always takes all); the bits "
                  "are the same with any count")->check(CLI::Range(1, 256));
  run->add_flag("-q,--quiet", quiet, "No progress line (the summary line stays)");
  run->add_option("--seed", seed, "Override the scene's seed")->check(CLI::Range(0LL, 4294967295LL));
  std::string simd_target;
  run->add_option("--simd", simd_target,
                  "SIMD target of the lane kernels: auto (the widest this CPU runs; default, or "
                  "DEM_SIMD), avx512, avx2, sse4 or scalar; every target gives the same bits");
  std::string ckpt_path;
  bool resume = false;
  run->add_option("--checkpoint", ckpt_path,
                  "Checkpoint file (default OUTPUT.ckpt.h5 when the scene's checkpoint section "
                  "sets an interval)");
  std::string save_state, start_from;
  run->add_option("--save-state", save_state,
                  "Write the end state to this file, for runs that continue it (--start-from)");
  run->add_option("--start-from", start_from,
                  "Continue the end state of another run (--save-state) whose scene has the same "
                  "physics and first stages; this scene's later stages (and its bonds) follow");
  bool save_open = false;
  run->add_flag("--save-state-open", save_open,
                "With --save-state: write the state at the stop of the scene's last stage, a "
                "compact stage at its target_packing, before the stage ends; a run whose "
                "compaction goes on to a higher target_packing continues it (--start-from), as "
                "does one that unloads from there, with the bits of a run from the fill");
  run->add_flag("--resume", resume,
                "Continue from the checkpoint if there is one (same scene and solver build), "
                "else start; the result has the same bits as an uninterrupted run");

  auto* check = app.add_subcommand("check", "Validate a scene and print its time steps, then exit");
  check->add_option("scene", scene_path, "Scene file (YAML)")->required();

  app.add_subcommand("keys", "Print the reference of every scene key (Markdown)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 1;  // --help is a ParseError too; usage errors exit 1
  }

  std::string cmd;
  for (int k = 0; k < argc; ++k) cmd += (k ? " " : "") + std::string(argv[k]);

  try {
    if (app.got_subcommand("keys")) {
      std::cout << dem::schema_markdown();
      return 0;
    }
    dem::simd::active();  // a DEM_SIMD this CPU cannot run is refused before any work
    if (!simd_target.empty()) dem::simd::force(simd_target);
    dem::Scene scene = dem::load_scene(scene_path);
    if (seed >= 0) scene.seed = static_cast<std::uint64_t>(seed);
    if (app.got_subcommand("check")) {
      dem::Simulation sim(scene);
      bool bonded = false;
      dem::Real s = sim.system().mass_scaling;  // the inertia factor in force
      for (const auto& stage : sim.stages()) {
        const dem::StageSpec& st = stage->spec();
        s = stage->mass_scaling(s);
        const auto cs = sim.critical(s);
        const dem::Real fraction = st.dt_fraction > 0 ? st.dt_fraction : scene.dt_fraction;
        fmt::print("{:<10} mass_scaling {:<8g} dt {:.4g} s = {:g} x dt_crit {:.4g} s ({}; Rayleigh "
                   "{:.4g} s, contact {:.4g} s){}\n",
                   st.name, s, fraction * cs.dt_crit, fraction, cs.dt_crit,
                   cs.limiting, cs.rayleigh, cs.contact,
                   bonded ? "; the bonds' own modes may lower it once they exist" : "");
        bonded = bonded || stage->makes_bonds();
      }
      fmt::print("scene ok\n");
      return 0;
    }
    {  // an output that cannot be written is refused before the run, not after it
      namespace fs = std::filesystem;
      const fs::path parent = fs::absolute(out_path).parent_path();
      std::error_code ec;
      fs::create_directories(parent, ec);
      if (ec || access(parent.c_str(), W_OK) != 0)
        throw std::runtime_error(fmt::format("cannot write to the output directory '{}'",
                                             parent.string()));
      if (fs::is_directory(out_path))
        throw std::runtime_error(fmt::format("output '{}' is a directory", out_path));
    }
    dem::RunOptions opt;
    opt.threads = threads;
    opt.progress = !quiet && isatty(STDERR_FILENO);
    opt.command_line = cmd;
    if (ckpt_path.empty() && (scene.checkpoint_every_steps > 0 || scene.checkpoint_every_seconds > 0))
      ckpt_path = out_path + ".ckpt.h5";
    opt.checkpoint_path = ckpt_path;
    if (resume && ckpt_path.empty())
      throw std::runtime_error("--resume needs a checkpoint: give --checkpoint or set the scene's "
                               "checkpoint.every_steps / every_seconds");
    opt.save_state = save_state;
    if (save_open) {
      if (save_state.empty()) throw std::runtime_error("--save-state-open needs --save-state FILE");
      const dem::StageSpec& last = scene.stages.back();
      if (last.type != "compact" || last.target_packing <= 0 || last.target_pressure > 0)
        throw std::runtime_error(fmt::format(
            "--save-state-open: the scene's last stage must be a compact stage that stops at its "
            "target_packing alone; {}'s is the {} stage '{}'{}", scene_path, last.type, last.name,
            last.type == "compact" ? " with a target_pressure" : ""));
      opt.save_state_open = true;
    }
    dem::Simulation sim(scene, opt);
    sim.threads_used();  // a bad DEM_PARTICLES_PER_THREAD is refused before any work
    if (!start_from.empty() && !(resume && std::filesystem::exists(ckpt_path))) sim.start_from(start_from);
    if (resume && std::filesystem::exists(ckpt_path)) {
      sim.resume(ckpt_path);
      if (!quiet) fmt::print(stderr, "dem: resuming from {}\n", ckpt_path);
    }
    dem::install_stop_handlers();  // SIGINT, SIGTERM: checkpoint and stop (exit 128 + signal)
    dem::RunRecord rec = sim.run();
    rec.str_attrs["scene_sha256"] = dem::sha256_hex(scene.text);
    dem::write_run_hdf5(rec, out_path);
    dem::write_xdmf(rec, out_path);
    dem::write_manifest(rec, out_path);
    if (!ckpt_path.empty()) {  // the run is complete: its checkpoint is stale
      std::error_code ec;
      std::filesystem::remove(ckpt_path, ec);
    }
    const std::string stages = sim.summary(rec);
    fmt::print("dem: {} particles, {} threads, {:.2f} s wall ->{} -> {}\n",
               sim.system().p.size(), sim.threads_used(), rec.num_attrs.at("wall_time_s"), stages, out_path);
    return 0;
  } catch (const dem::SceneError& e) {
    fmt::print(stderr, "dem: invalid scene: {}\n", e.what());
    return 2;
  } catch (const dem::InstabilityError& e) {
    fmt::print(stderr, "dem: stopped, no output written: {}\n", e.what());
    return 3;
  } catch (const dem::Interrupted& e) {
    fmt::print(stderr, "dem: {}\n", e.what());
    return 128 + e.signal;
  } catch (const dem::CheckpointError& e) {
    fmt::print(stderr, "dem: checkpoint refused, nothing run: {}\n", e.what());
    return 4;
  } catch (const std::exception& e) {
    fmt::print(stderr, "dem: error: {}\n", e.what());
    return 1;
  }
}
