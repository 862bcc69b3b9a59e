#include <unistd.h>

#include <cstdio>
#include <filesystem>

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
    h5::attr(c.id(), "wall_ids", "j < 0 is a wall: -1 lower punch, -2 upper punch, -3 die");
    h5::write(c.id(), "i", ci);
    h5::write(c.id(), "j", cj);
    h5::write(c.id(), "fn", fn);
    h5::write(c.id(), "ft", ft);
    h5::write(c.id(), "overlap", ov);
  }
  h5::attr(snaps.id(), "order", labels);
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
