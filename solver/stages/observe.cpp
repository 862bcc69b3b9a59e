// What a run records as it goes: the time-series rows and the snapshots.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "stages/clock.hpp"
#include "stages/simulation.hpp"

namespace dem {

using stage_clock::now_s;

namespace {
const std::vector<std::string> kColumns = {
    "time",          "step",           "top_z",          "bottom_z",      "force_top",
    "force_bottom",  "force_die",      "force_die_axial", "pressure_top", "packing",
    "kinetic_energy", "elastic_energy", "n_contacts",    "n_wall_contacts", "coordination",
    "inertial_number", "energy_ratio"};
}  // namespace

std::vector<std::string> Simulation::columns() const {
  std::vector<std::string> c = kColumns;
  if (scene_.bonds)
    for (const char* k : {"bond_energy", "n_bonds", "n_broken_tension", "n_broken_shear"})
      c.push_back(k);
  if (h0_ > 0)
    for (const char* k : {"strain", "stress"}) c.push_back(k);
  return c;
}

Real Simulation::strain() const {
  return h0_ > 0 ? (h0_ - (sys_.walls.top_z - sys_.walls.bottom_z)) / h0_ : std::nan("");
}

void Simulation::sample(StageRecord& r, const Observables& o) {
  const Walls& w = sys_.walls;
  const WallLoads& l = sys_.loads;
  const Real area = die_area();
  const Real p_top = l.top / area;
  const Real gap = w.top_z - w.bottom_z;
  const Real strain_rate = gap > 0 ? std::abs(w.top_vz) / gap : 0;
  const Real inertial = p_top > 0 ? strain_rate * d_mean_ *
                                        std::sqrt(scene_.particle.density * sys_.mass_scaling / p_top)
                                  : std::nan("");
  const Real ratio = o.elastic_energy > 0 ? o.kinetic_energy / o.elastic_energy : std::nan("");
  const Real coord = sys_.p.size() ? 2.0 * o.n_contacts / sys_.p.size() : 0;
  std::vector<double> row = {sys_.time, double(sys_.step), w.top_z, w.bottom_z, l.top,
                             l.bottom, l.die_radial, l.die_axial, p_top, packing(),
                             o.kinetic_energy, o.elastic_energy, double(o.n_contacts),
                             double(o.n_wall_contacts), coord, inertial, ratio};
  if (scene_.bonds) {
    row.push_back(o.bond_energy);
    row.push_back(double(o.n_bonds));
    row.push_back(double(o.n_broken_tension));
    row.push_back(double(o.n_broken_shear));
  }
  if (h0_ > 0) {
    row.push_back(strain());
    row.push_back(l.top / area0_);
  }
  r.ts.push(row);
}


void Simulation::snapshot(const std::string& label, const std::string& stage, RunRecord& rec) {
  // time spent here beyond observe() (which its own kernel time counts)
  const double t_start = now_s(), obs_start = engine_->times().observe;
  struct AddTime {
    double& acc;
    double t0, obs0;
    const EngineBase& e;
    ~AddTime() { acc += (now_s() - t0) - (e.times().observe - obs0); }
  } add_time{snapshot_s_, t_start, obs_start, *engine_};
  engine_->observe(sys_);
  const Particles& p = sys_.p;
  SnapshotRecord s;
  s.label = label;
  s.stage = stage;
  s.attrs = {{"time", sys_.time},         {"step", double(sys_.step)},
             {"packing", packing()},      {"pressure_top", sys_.loads.top / die_area()},
             {"top_z", sys_.walls.top_z}, {"bottom_z", sys_.walls.bottom_z}};
  std::vector<Index> by_id(p.size());
  std::iota(by_id.begin(), by_id.end(), 0);
  std::sort(by_id.begin(), by_id.end(), [&](Index a, Index b) { return p.id[a] < p.id[b]; });
  for (Index k : by_id) {
    s.id.push_back(p.id[k]);
    s.x.push_back(p.x[k]);
    s.v.push_back(p.v[k]);
    s.w.push_back(p.w[k]);
    s.f.push_back(p.f[k]);
    s.r.push_back(p.r[k]);
  }
  if (const BondSet* b = engine_->bonds()) {
    s.has_bonds = true;
    s.bonds = b->records(p);
    std::sort(s.bonds.begin(), s.bonds.end(), [](const BondRecord& a, const BondRecord& c) {
      return a.i != c.i ? a.i < c.i : a.j < c.j;
    });
    const std::vector<int> per = b->broken_per_particle(p.size());
    for (Index k : by_id) s.broken.push_back(per[k]);
    s.attrs["strain"] = strain();
  }
  s.contacts = engine_->contacts(sys_);
  std::sort(s.contacts.begin(), s.contacts.end(), [](const ContactRecord& a, const ContactRecord& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  rec.snapshots.push_back(std::move(s));
}

}  // namespace dem
