#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <unordered_map>

#include <fmt/format.h>

#include "io/h5.hpp"
#include "io/run_record.hpp"

namespace dem {

namespace {

void write_contents(const RunRecord& run, hid_t file) {
  for (const auto& [k, v] : run.str_attrs) h5::attr(file, k, v);
  for (const auto& [k, v] : run.num_attrs) h5::attr(file, k, v);
  std::string names;
  for (const auto& s : run.stages) names += (names.empty() ? "" : ",") + s.name;
  h5::attr(file, "stages", names);

  h5::Handle ts = h5::create_group(file, "timeseries");
  for (const auto& st : run.stages) {
    h5::Handle g = h5::create_group(ts.id(), st.name);
    h5::attr(g.id(), "type", st.type);
    for (const auto& [k, v] : st.num_attrs) h5::attr(g.id(), k, v);
    for (const auto& [k, v] : st.str_attrs) h5::attr(g.id(), k, v);
    for (std::size_t c = 0; c < st.ts.names.size(); ++c) h5::write(g.id(), st.ts.names[c], st.ts.cols[c]);
  }

  h5::Handle snaps = h5::create_group(file, "snapshots");
  h5::Handle conts = h5::create_group(file, "contacts");
  std::string labels;
  for (const auto& sn : run.snapshots) {
    labels += (labels.empty() ? "" : ",") + sn.label;
    h5::Handle g = h5::create_group(snaps.id(), sn.label);
    h5::attr(g.id(), "stage", sn.stage);
    for (const auto& [k, v] : sn.attrs) h5::attr(g.id(), k, v);
    h5::write(g.id(), "id", sn.id);
    h5::write(g.id(), "position", sn.x);
    h5::write(g.id(), "radius", sn.r);
    h5::write(g.id(), "velocity", sn.v);
    h5::write(g.id(), "omega", sn.w);
    h5::write(g.id(), "force", sn.f);

    h5::Handle c = h5::create_group(conts.id(), sn.label);
    std::vector<std::int64_t> ci, cj;
    std::vector<double> fn, ft, ov;
    for (const auto& r : sn.contacts) {
      ci.push_back(r.i);
      cj.push_back(r.j);
      fn.push_back(r.fn);
      ft.push_back(r.ft);
      ov.push_back(r.overlap);
    }
    // row indices of particle-particle contacts into the snapshot's arrays (ParaView lines)
    std::unordered_map<std::int64_t, std::int64_t> row;
    for (std::size_t k = 0; k < sn.id.size(); ++k) row[sn.id[k]] = std::int64_t(k);
    std::vector<std::int64_t> pair_index;
    std::vector<double> pair_fn;
    for (const auto& r : sn.contacts)
      if (r.j >= 0) {
        pair_index.push_back(row.at(r.i));
        pair_index.push_back(row.at(r.j));
        pair_fn.push_back(r.fn);
      }
    h5::write_pairs(c.id(), "pair_index", pair_index);
    h5::write(c.id(), "pair_fn", pair_fn);
    h5::attr(c.id(), "wall_ids", "j < 0 is a wall: -1 lower punch, -2 upper punch, -3 die");
    h5::write(c.id(), "i", ci);
    h5::write(c.id(), "j", cj);
    h5::write(c.id(), "fn", fn);
    h5::write(c.id(), "ft", ft);
    h5::write(c.id(), "overlap", ov);
  }
  h5::attr(snaps.id(), "order", labels);

  if (!run.bonds.present) return;
  h5::Handle bg = h5::create_group(file, "bonds");
  for (const auto& [k, v] : run.bonds.num_attrs) h5::attr(bg.id(), k, v);
  for (const auto& [k, v] : run.bonds.str_attrs) h5::attr(bg.id(), k, v);
  {
    h5::Handle br = h5::create_group(bg.id(), "breaks");
    h5::attr(br.id(), "mode_codes", "1 = tension, 2 = shear");
    h5::attr(br.id(), "angle_definition", "angle between the bond axis and the vertical [deg], 0-90");
    std::vector<double> t, step, strain, ang, sig, tau, top;
    std::vector<std::int64_t> bi, bj, mode;
    for (std::size_t k = 0; k < run.bonds.breaks.size(); ++k) {
      const BondBreak& b = run.bonds.breaks[k];
      t.push_back(b.time);
      step.push_back(double(b.step));
      strain.push_back(run.bonds.strain[k]);
      bi.push_back(b.i);
      bj.push_back(b.j);
      mode.push_back(static_cast<std::int64_t>(b.mode));
      ang.push_back(b.angle_deg);
      sig.push_back(b.sigma);
      tau.push_back(b.tau);
      top.push_back(b.top_z);
    }
    h5::write(br.id(), "time", t);
    h5::write(br.id(), "step", step);
    h5::write(br.id(), "strain", strain);
    h5::write(br.id(), "i", bi);
    h5::write(br.id(), "j", bj);
    h5::write(br.id(), "mode", mode);
    h5::write(br.id(), "angle_deg", ang);
    h5::write(br.id(), "sigma", sig);
    h5::write(br.id(), "tau", tau);
    h5::write(br.id(), "top_z", top);
  }
  for (const auto& sn : run.snapshots) {
    if (!sn.has_bonds) continue;
    h5::Handle g = h5::create_group(bg.id(), sn.label);
    std::vector<std::int64_t> bi, bj;
    std::vector<double> rad, fn, fs, mt, mb;
    for (const auto& b : sn.bonds) {
      bi.push_back(b.i);
      bj.push_back(b.j);
      rad.push_back(b.radius);
      fn.push_back(b.fn);
      fs.push_back(b.fs);
      mt.push_back(b.mt);
      mb.push_back(b.mb);
    }
    h5::attr(g.id(), "fields", "intact bonds: particle ids i, j; radius R_b [m]; normal force fn "
                               "(compression +) [N]; |shear force| fs [N]; |twist| mt, |bending| mb [N m]");
    h5::write(g.id(), "i", bi);
    h5::write(g.id(), "j", bj);
    h5::write(g.id(), "radius", rad);
    h5::write(g.id(), "fn", fn);
    h5::write(g.id(), "fs", fs);
    h5::write(g.id(), "mt", mt);
    h5::write(g.id(), "mb", mb);
    std::unordered_map<std::int64_t, std::int64_t> row;
    for (std::size_t k = 0; k < sn.id.size(); ++k) row[sn.id[k]] = std::int64_t(k);
    std::vector<std::int64_t> pair_index;
    for (const auto& b : sn.bonds) {
      pair_index.push_back(row.at(b.i));
      pair_index.push_back(row.at(b.j));
    }
    h5::write_pairs(g.id(), "pair_index", pair_index);
    h5::Handle sg(H5Gopen2(snaps.id(), sn.label.c_str(), H5P_DEFAULT), H5Gclose);
    h5::write(sg.id(), "broken_bonds", sn.broken);
  }
}

}  // namespace

void write_run_hdf5(const RunRecord& run, const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path tmp = target.parent_path() /
                       fmt::format(".{}.tmp-{}", target.filename().string(), static_cast<long>(getpid()));
  try {
    {
      h5::Handle f = h5::create_file(tmp.string());
      write_contents(run, f.id());
    }
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

}  // namespace dem
