#include "stages/simulation.hpp"

#include <omp.h>
#include <unistd.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <array>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <csignal>

#include "contact/law_select.hpp"
#include "core/interrupt.hpp"
#include "core/rng.hpp"
#include "io/h5.hpp"
#include "revision.hpp"

namespace dem {

namespace {
/// CPU time of this process so far, every thread, user + system [s].
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double now_s() {
  using C = std::chrono::steady_clock;
  return std::chrono::duration<double>(C::now().time_since_epoch()).count();
}
std::string iso_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}
const std::vector<std::string> kColumns = {
    "time",          "step",           "top_z",          "bottom_z",      "force_top",
    "force_bottom",  "force_die",      "force_die_axial", "pressure_top", "packing",
    "kinetic_energy", "elastic_energy", "n_contacts",    "n_wall_contacts", "coordination",
    "inertial_number", "energy_ratio"};
}  // namespace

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
  sys_.gravity = Vec3(0, 0, -scene_.gravity);
  if (!scene_.from_file.empty()) load_file(scene_.from_file);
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

void Simulation::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SceneError("cannot read particle file " + path);
  std::string line;
  Particles& p = sys_.p;
  p.resize(0);
  std::vector<std::int64_t> ids;
  std::vector<Vec3> xs;
  std::vector<Real> rs;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::int64_t id;
    double x, y, z, d;
    if (!(ss >> id >> x >> y >> z >> d))
      throw SceneError(fmt::format("{}:{}: expected 'id x y z d'", path, lineno));
    if (!(d > 0) || d < scene_.d_min * (1 - 1e-9) || d > scene_.d_max * (1 + 1e-9))
      throw SceneError(fmt::format("{}:{}: diameter {:g} m outside particles.diameter_min..max "
                                   "[{:g}, {:g}]", path, lineno, d, scene_.d_min, scene_.d_max));
    ids.push_back(id);
    xs.emplace_back(x, y, z);
    rs.push_back(0.5 * d);
  }
  p.resize(xs.size());
  for (std::size_t k = 0; k < xs.size(); ++k) {
    p.id[k] = ids[k];
    p.x[k] = xs[k];
    p.r[k] = rs[k];
  }
  p.set_mass(scene_.particle.density, 1.0);
  volume_ = sys_.total_volume();
  Real top = 0, dsum = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    top = std::max(top, p.x[k].z() + p.r[k]);
    dsum += 2 * p.r[k];
  }
  d_mean_ = dsum / std::max<std::size_t>(1, p.size());
  sys_.walls.bottom_z = 0;
  sys_.walls.top_z = scene_.lid_z > 0 ? scene_.lid_z : top;
}

Real Simulation::generate(Real packing_target) {
  Rng rng(scene_.seed);
  const long n = scene_.count;
  std::vector<Real> d(n);
  for (auto& x : d) x = rng.uniform(scene_.d_min, scene_.d_max);
  // Largest first: the small ones fill the gaps the large ones leave.
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return d[a] > d[b]; });
  Real vol = 0;
  for (Real x : d) vol += kPi / 6 * x * x * x;
  const Real rc = sys_.walls.die_radius;
  Real height = vol / (packing_target * kPi * rc * rc);
  const Real cell = scene_.d_max;
  std::unordered_map<long, std::vector<Index>> grid;
  auto key = [&](long a, long b, long c) { return (c * 4096 + (b + 2048)) * 4096 + (a + 2048); };
  auto cell_of = [&](Real v) { return long(std::floor(v / cell)); };
  Particles& p = sys_.p;
  p.resize(n);
  for (Index idx : order) {
    const Real r = 0.5 * d[idx];
    Vec3 x;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 0 && attempt % 500 == 0) height *= 1.05;  // crowded: the bed grows
      const Real rr = (rc - r) * std::sqrt(rng.uniform());
      const Real th = 2 * kPi * rng.uniform();
      x = Vec3(rr * std::cos(th), rr * std::sin(th), r + (height - 2 * r) * rng.uniform());
      bool ok = true;
      const long cx = cell_of(x.x()), cy = cell_of(x.y()), cz = cell_of(x.z());
      for (long a = cx - 1; a <= cx + 1 && ok; ++a)
        for (long b = cy - 1; b <= cy + 1 && ok; ++b)
          for (long c = cz - 1; c <= cz + 1 && ok; ++c) {
            auto it = grid.find(key(a, b, c));
            if (it == grid.end()) continue;
            for (Index o : it->second) {
              const Real s = r + p.r[o];
              if ((p.x[o] - x).squaredNorm() < s * s) {
                ok = false;
                break;
              }
            }
          }
      if (ok) break;
    }
    p.id[idx] = idx;
    p.x[idx] = x;
    p.r[idx] = r;
    grid[key(cell_of(x.x()), cell_of(x.y()), cell_of(x.z()))].push_back(idx);
  }
  p.set_mass(scene_.particle.density, 1.0);
  volume_ = sys_.total_volume();
  d_mean_ = 0;
  for (Real x : d) d_mean_ += x / n;
  sys_.walls.bottom_z = 0;
  sys_.walls.top_z = height;
  return height;
}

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

bool Simulation::begin_stage(const StageSpec& st, RunRecord& rec) {
  StageRun& c = cur_;
  c.begun = true;
  StageRecord& r = c.r;
  r = StageRecord{};
  r.name = st.name;
  r.type = st.type;
  restart_stage_clock();
  stage_step0_ = sys_.step;
  Walls& w = sys_.walls;
  c.breaks0 = engine_->bonds() ? engine_->bonds()->breaks().size() : 0;

  Real s = st.type == "fill" ? 1.0 : (st.type == "hold" ? sys_.mass_scaling : st.mass_scaling);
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
  sys_.local_damping =
      (st.type == "fill" || st.type == "relax") ? st.local_damping : 0.0;
  sys_.gravity = Vec3(0, 0, -scene_.gravity * (st.type == "fill" ? st.gravity_scale : 1.0));
  if (st.type == "relax" && st.remove_die) w.active[Walls::kDie] = false;
  w.top_vz = 0;

  if (st.type == "bond") {
    // no steps: bonds between the pairs that touch now
    const std::size_t within = engine_->create_bonds(sys_, scene_.bond);
    const BondSet& b = *engine_->bonds();
    Real rsum = 0, rmin = b.size() ? b.radius(0) : 0, rmax = 0, lsum = 0;
    for (std::size_t k = 0; k < b.size(); ++k) {
      rsum += b.radius(k);
      rmin = std::min(rmin, b.radius(k));
      rmax = std::max(rmax, b.radius(k));
      lsum += b.length0(k);
    }
    const Real nb = std::max<Real>(1, Real(b.size()));
    rec.bonds.present = true;
    rec.bonds.num_attrs = {{"created", double(b.size())},
                           {"pairs_within_tolerance", double(within)},
                           {"created_time", sys_.time},
                           {"created_step", double(sys_.step)},
                           {"radius_multiplier", scene_.bond.lambda},
                           {"youngs_modulus", scene_.bond.youngs},
                           {"stiffness_ratio", scene_.bond.stiffness_ratio},
                           {"strength", scene_.bond.strength},
                           {"gap_tolerance", scene_.bond.gap_tolerance},
                           {"radius_mean", rsum / nb},
                           {"radius_min", rmin},
                           {"radius_max", rmax},
                           {"length_mean", lsum / nb},
                           {"bonds_per_particle", 2.0 * b.size() / std::max<std::size_t>(1, sys_.p.size())}};
    rec.bonds.str_attrs = {
        {"radius_reading", scene_.bond.radius_reading},
        {"radius_definition",
         scene_.bond.radius_reading == "contact"
             ? "R_b = lambda sqrt(R* delta_max): the flattened contact left by the compaction"
             : "R_b = lambda min(R_i, R_j)"},
        {"failure", "tension: -F_n/A + |M_b| R_b/I >= sigma_b; shear: |F_s|/A + |M_t| R_b/J >= "
                    "sigma_b; both in one step: the larger names the mode"}};
    r.ts = Series(columns());
    sample(r, engine_->observe(sys_));
    snapshot(st.name + "_end", st.name, rec);
    r.num_attrs = {{"bonds_created", double(b.size())},
                   {"pairs_within_tolerance", double(within)},
                   {"mass_scaling", s},
                   {"steps", 0.0},
                   {"wall_time_s", now_s() - stage_wall_start_}};
    r.str_attrs = {{"stop_reason", "bonded"}, {"radius_reading", scene_.bond.radius_reading}};
    rec.stages.push_back(std::move(r));
    return false;
  }

  if (st.type == "compact" || st.type == "unload" || st.type == "compress") {
    const bool onto_bed = (st.type == "compact" && rec.stages.size() && rec.stages.back().type == "fill") ||
                          st.type == "compress";
    if (onto_bed) {
      Real top = w.bottom_z;  // the punch onto the bed's top, touching nothing
      for (std::size_t k = 0; k < sys_.p.size(); ++k)
        top = std::max(top, sys_.p.x[k].z() + sys_.p.r[k]);
      w.top_z = top;
    }
    w.top_vz = st.type == "unload" ? st.velocity : -st.velocity;
  }
  if (st.type == "compress") {
    h0_ = w.top_z - w.bottom_z;
    area0_ = die_area();
    for (std::size_t k = 0; k < sys_.p.size(); ++k)
      c.compact_radius = std::max(c.compact_radius, std::hypot(sys_.p.x[k].x(), sys_.p.x[k].y()) + sys_.p.r[k]);
    // the punch now rests on the highest particle: the loads of the previous position are stale
    sys_.loads.top = 0;
    sys_.loads.n_top = 0;
  }
  r.ts = Series(columns());
  c.cs = critical(s);
  c.dt = (st.dt_fraction > 0 ? st.dt_fraction : scene_.dt_fraction) * c.cs.dt_crit;
  const Real dt = c.dt;
  if (!primed_) {
    engine_->prime(sys_, dt);
    primed_ = true;
  }
  sample(r, engine_->observe(sys_));

  c.pending = st.type == "compress" ? st.snapshot_strains : st.snapshot_packings;
  std::sort(c.pending.begin(), c.pending.end());
  const Real g_eff = scene_.gravity * st.gravity_scale;
  c.t_fall = st.type == "fill" ? std::sqrt(2 * (w.top_z - w.bottom_z) / g_eff) : 0;
  const Real m_mean = scene_.particle.density * kPi / 6 * d_mean_ * d_mean_ * d_mean_;
  c.ke_ref = st.ke_ratio * double(sys_.p.size()) * m_mean * g_eff * d_mean_;
  c.t0 = sys_.time;
  c.steps0 = sys_.step;
  return true;
}

/// The stage's steps until its stop condition, from wherever cur_ stands (a fresh stage or
/// one restored from a checkpoint).
void Simulation::loop_stage(const StageSpec& st, RunRecord& rec) {
  StageRun& c = cur_;
  StageRecord& r = c.r;
  const Real dt = c.dt;
  const long every = scene_.output_every;
  const Real t0 = c.t0;
  const long steps0 = c.steps0;
  std::vector<Real>& pending = c.pending;
  Real& peak_stress = c.peak_stress;
  Real& peak_strain = c.peak_strain;
  const Real t_fall = c.t_fall, ke_ref = c.ke_ref;
  std::string& stop = c.stop;
  for (;;) {
    engine_->step(sys_, dt);
    const long ks = sys_.step - steps0;
    bool done = false;
    bool sampled = false;
    if (st.type == "fill") {
      if (ks % every == 0 && sys_.time - t0 >= t_fall) {
        const Observables o = engine_->observe(sys_);
        sample(r, o);
        sampled = true;
        if (o.kinetic_energy < ke_ref) {
          c.settled = true;
          done = true;
          stop = "settled";
        }
      }
      if (!done && sys_.time - t0 >= st.max_time) {
        done = true;
        stop = "max_time";
      }
      progress(st, std::min(1.0, (sys_.time - t0) / st.max_time), false);
    } else if (st.type == "compact") {
      const Real phi = packing();
      while (!pending.empty() && phi >= pending.front()) {
        snapshot(fmt::format("{}_{:.3f}", st.name, pending.front()), st.name, rec);
        pending.erase(pending.begin());
      }
      if (st.target_packing > 0 && phi >= st.target_packing) {
        done = true;
        stop = "target_packing";
      }
      if (st.target_pressure > 0 && sys_.loads.top / die_area() >= st.target_pressure) {
        done = true;
        stop = "target_pressure";
      }
      const Real frac = st.target_packing > 0 ? phi / st.target_packing : 0;
      progress(st, frac, false);
    } else if (st.type == "compress") {
      const Real e = strain();
      const Real sigma = sys_.loads.top / area0_;
      if (sigma > peak_stress) {
        peak_stress = sigma;
        peak_strain = e;
      }
      while (!pending.empty() && e >= pending.front()) {
        snapshot(fmt::format("{}_strain_{:.4f}", st.name, pending.front()), st.name, rec);
        pending.erase(pending.begin());
      }
      if (e >= st.final_strain) {
        done = true;
        stop = "final_strain";
      }
      progress(st, e / st.final_strain, false);
    } else if (st.type == "unload") {
      // The punch has left the compact when it no longer pushes on it. With liquid
      // bridges a few particles may stay stuck to the punch face, so "no particle
      // touching" alone would never come.
      if (sys_.loads.n_top == 0) {
        done = true;
        stop = "contact_lost";
      } else if (sys_.loads.top <= 0) {
        done = true;
        stop = "punch_force_zero";
      }
      progress(st, 0, false);
    } else if (st.type == "hold" || st.type == "relax") {
      if (ks >= st.steps) {
        done = true;
        stop = "steps";
      }
      progress(st, double(ks) / st.steps, false);
    }
    if (!done && st.max_steps > 0 && ks >= st.max_steps) {
      done = true;
      stop = "max_steps";
    }
    if (!sampled && (done || ks % every == 0)) sample(r, engine_->observe(sys_));
    if (done) break;
    maybe_checkpoint(rec);
    if (g_stop_signal.load(std::memory_order_relaxed) != 0) stop_on_signal(rec);
  }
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

void Simulation::end_stage(const StageSpec& st, RunRecord& rec) {
  StageRun& c = cur_;
  StageRecord& r = c.r;
  Walls& w = sys_.walls;
  const CriticalStep& cs = c.cs;
  const Real dt = c.dt, t0 = c.t0, s = sys_.mass_scaling, ke_ref = c.ke_ref;
  const long steps0 = c.steps0;
  const std::size_t breaks0 = c.breaks0;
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
  if (st.type == "fill") {
    r.num_attrs["settled"] = c.settled ? 1 : 0;
    r.num_attrs["local_damping"] = st.local_damping;
    r.num_attrs["gravity_scale"] = st.gravity_scale;
    r.num_attrs["ke_threshold_J"] = ke_ref;
  }
  if (st.type == "relax") {
    r.num_attrs["local_damping"] = st.local_damping;
    r.num_attrs["relax_steps"] = double(st.steps);
    r.num_attrs["relax_time_s"] = sys_.time - t0;
    r.num_attrs["die_removed"] = st.remove_die ? 1 : 0;
  }
  if (st.type == "compress") {
    r.num_attrs["initial_height"] = h0_;
    r.num_attrs["cross_section"] = area0_;
    // the free compact is wider than the die it was pressed in (radial spring-back): its outer
    // radius at the start, for a stress on the compact's own section (area ratio die/compact)
    r.num_attrs["compact_radius"] = c.compact_radius;
    r.num_attrs["cross_section_compact"] = kPi * c.compact_radius * c.compact_radius;
    r.num_attrs["final_strain"] = st.final_strain;
    r.num_attrs["strength"] = c.peak_stress;
    r.num_attrs["strain_at_peak"] = c.peak_strain;
    r.num_attrs["strain_rate"] = st.velocity / h0_;
    r.str_attrs["stress_definition"] = "punch force / (pi D^2/4), D the die diameter";
    r.str_attrs["strain_definition"] = "punch displacement / compact height at the start";
  }
  if (const BondSet* b = engine_->bonds()) {
    r.num_attrs["bonds_intact"] = double(b->intact());
    r.num_attrs["bonds_broken_tension"] = double(b->broken(BreakMode::Tension));
    r.num_attrs["bonds_broken_shear"] = double(b->broken(BreakMode::Shear));
    // strain of each break in this stage, against this stage's compact height
    const auto& br = b->breaks();
    for (std::size_t k = breaks0; k < br.size(); ++k) {
      rec.bonds.breaks.push_back(br[k]);
      rec.bonds.strain.push_back(st.type == "compress" || h0_ > 0
                                     ? (h0_ - (br[k].top_z - w.bottom_z)) / h0_
                                     : std::nan(""));
    }
  }
  r.str_attrs["stop_reason"] = c.stop;
  r.str_attrs["dt_limit"] = cs.limiting;
  rec.stages.push_back(std::move(r));
}


// ---- the run, checkpoints and resume ---------------------------------------------------------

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
}  // namespace

void Simulation::start_from(const std::string& path) {
  resume(path, true);
  const std::size_t done = cur_.index;
  if (cur_.begun || done == 0)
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
    if (scene_.stages[k].type == "bond")
      throw CheckpointError(fmt::format("{}: the saved run made its bonds already", path));
  started_from_ = path;
  started_from_sha_ = saved_scene_sha_;
  started_from_scene_ = saved_scene_;
  stages_inherited_ = static_cast<long>(done);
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
  while (cur_.index < scene_.stages.size()) {
    const StageSpec& st = scene_.stages[cur_.index];
    if (!cur_.begun) {
      restart_stage_clock();
      if (st.type == "fill") generate(st.packing);
      if (begin_stage(st, rec)) {
        loop_stage(st, rec);
        end_stage(st, rec);
      }
    } else {  // restored in the middle of this stage
      restart_stage_clock();
      stage_step0_ = sys_.step;
      loop_stage(st, rec);
      end_stage(st, rec);
    }
    const std::size_t next = cur_.index + 1;
    cur_ = StageRun{};
    cur_.index = next;
  }
  if (!opt_.save_state.empty()) save_state(opt_.save_state);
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
  }
  if (resumes_ > 0) {
    rec.str_attrs["resumed_from"] = resumed_from_;
    rec.str_attrs["resumed_stage"] = resumed_stage_;
    rec.num_attrs["resumed_at_step"] = double(resumed_at_step_);
  }
  return std::move(rec);
}

}  // namespace dem
