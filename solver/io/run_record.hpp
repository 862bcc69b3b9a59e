#pragma once
// Everything a run writes, gathered in memory and written once at the end.
#include <map>
#include <string>
#include <vector>

#include "integrate/engine.hpp"

namespace dem {

struct Series {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  Series() = default;
  explicit Series(std::vector<std::string> n) : names(std::move(n)), cols(names.size()) {}
  void push(const std::vector<double>& row) {
    for (std::size_t k = 0; k < cols.size(); ++k) cols[k].push_back(row[k]);
  }
  std::size_t rows() const { return cols.empty() ? 0 : cols[0].size(); }
};

struct StageRecord {
  std::string name, type;
  Series ts;
  std::map<std::string, double> num_attrs;       // dt, dt_crit, mass_scaling, steps, wall_time_s ...
  std::map<std::string, std::string> str_attrs;  // stop_reason, dt_limit ...
};

struct SnapshotRecord {
  std::string label, stage;
  std::map<std::string, double> attrs;  // time, packing, pressure_top, top_z, bottom_z
  std::vector<std::int64_t> id;
  std::vector<Vec3> x, v, w, f;
  std::vector<Real> r;
  std::vector<ContactRecord> contacts;
  bool has_bonds = false;
  std::vector<BondRecord> bonds;  // intact bonds
  std::vector<std::int64_t> broken;  // per particle (id order): its broken bonds
};

/// Parallel bonds of a run: how they were made and every break.
struct BondLog {
  bool present = false;
  std::map<std::string, double> num_attrs;
  std::map<std::string, std::string> str_attrs;
  std::vector<BondBreak> breaks;
  std::vector<Real> strain;  // axial strain of the unconfined compression at each break
};

struct RunRecord {
  std::map<std::string, std::string> str_attrs;  // scene, git_revision, compiler, ...
  std::map<std::string, double> num_attrs;       // wall_time_s, threads, seed ...
  std::vector<StageRecord> stages;
  std::vector<SnapshotRecord> snapshots;
  BondLog bonds;
};

/// Writes `path` through a temporary file in the same directory, renamed only
/// when complete: an interrupted run never leaves a finished-looking file.
void write_run_hdf5(const RunRecord& run, const std::string& path);

}  // namespace dem
