#include "io/xdmf.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

namespace dem {

std::string xdmf_path(const std::string& run_file) {
  std::filesystem::path p(run_file);
  p.replace_extension(".xmf");
  return p.string();
}

namespace {

std::string item(const std::string& h5, const std::string& path, std::size_t rows, int cols,
                 const char* type, int precision) {
  const std::string dims = cols > 1 ? fmt::format("{} {}", rows, cols) : fmt::format("{}", rows);
  return fmt::format(
      "<DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{}:{}</DataItem>",
      dims, type, precision, h5, path);
}

std::string attribute(const std::string& name, const std::string& center, int cols,
                      const std::string& data) {
  return fmt::format("        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">{}</Attribute>\n",
                     name, cols == 3 ? "Vector" : "Scalar", center, data);
}

}  // namespace

void write_xdmf(const RunRecord& run, const std::string& run_file) {
  namespace fs = std::filesystem;
  const std::string h5 = fs::path(run_file).filename().string();
  std::string particles, contacts, bonds;
  for (std::size_t q = 0; q < run.snapshots.size(); ++q) {
    const SnapshotRecord& sn = run.snapshots[q];
    auto time_of = [](const SnapshotRecord& r) { return r.attrs.count("time") ? r.attrs.at("time") : 0.0; };
    // one state per time: a snapshot at the time of the next one (a stage that took no step,
    // e.g. bond right after relax) is the same state, superseded by the later snapshot
    if (q + 1 < run.snapshots.size() && time_of(run.snapshots[q + 1]) == time_of(sn)) continue;
    const std::size_t n = sn.id.size();
    const std::string base = "/snapshots/" + sn.label;
    const double t = sn.attrs.count("time") ? sn.attrs.at("time") : 0.0;
    const std::string geometry = fmt::format(
        "        <Geometry GeometryType=\"XYZ\">{}</Geometry>\n", item(h5, base + "/position", n, 3, "Float", 8));
    std::string g = fmt::format("      <Grid Name=\"{}\" GridType=\"Uniform\">\n        <Time Value=\"{:.17g}\"/>\n"
                                "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\"/>\n",
                                sn.label, t, n);
    g += geometry;
    g += attribute("id", "Node", 1, item(h5, base + "/id", n, 1, "Int", 8));
    g += attribute("radius", "Node", 1, item(h5, base + "/radius", n, 1, "Float", 8));
    for (const char* v : {"velocity", "omega", "force"})
      g += attribute(v, "Node", 3, item(h5, base + "/" + v, n, 3, "Float", 8));
    if (sn.has_bonds) g += attribute("broken_bonds", "Node", 1, item(h5, base + "/broken_bonds", n, 1, "Int", 8));
    particles += g + "      </Grid>\n";

    std::size_t m = 0;
    for (const auto& c : sn.contacts) m += c.j >= 0;
    std::string cg = fmt::format("      <Grid Name=\"{}\" GridType=\"Uniform\">\n        <Time Value=\"{:.17g}\"/>\n"
                                 "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"{}\" NodesPerElement=\"2\">{}</Topology>\n",
                                 sn.label, t, m, item(h5, "/contacts/" + sn.label + "/pair_index", m, 2, "Int", 8));
    cg += geometry;
    cg += attribute("fn", "Cell", 1, item(h5, "/contacts/" + sn.label + "/pair_fn", m, 1, "Float", 8));
    if (m > 0) contacts += cg + "      </Grid>\n";  // an empty network has no grid

    if (sn.has_bonds && !sn.bonds.empty()) {
      const std::size_t nb = sn.bonds.size();
      const std::string bb = "/bonds/" + sn.label;
      std::string b = fmt::format("      <Grid Name=\"{}\" GridType=\"Uniform\">\n        <Time Value=\"{:.17g}\"/>\n"
                                  "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"{}\" NodesPerElement=\"2\">{}</Topology>\n",
                                  sn.label, t, nb, item(h5, bb + "/pair_index", nb, 2, "Int", 8));
      b += geometry;
      for (const char* v : {"radius", "fn", "fs", "mt", "mb"})
        b += attribute(std::string("bond_") + v, "Cell", 1, item(h5, bb + "/" + v, nb, 1, "Float", 8));
      bonds += b + "      </Grid>\n";
    }
  }
  std::string doc = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
  auto collection = [&](const char* name, const std::string& grids) {
    if (grids.empty()) return;
    doc += fmt::format("    <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n{}    </Grid>\n",
                       name, grids);
  };
  collection("particles", particles);
  collection("contacts", contacts);
  collection("bonds", bonds);
  doc += "  </Domain>\n</Xdmf>\n";
  const fs::path target(xdmf_path(run_file));
  const fs::path tmp = target.parent_path() /
                       fmt::format(".{}.tmp-{}", target.filename().string(), static_cast<long>(getpid()));
  {
    std::ofstream out(tmp);
    out << doc;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, target);
}

}  // namespace dem
