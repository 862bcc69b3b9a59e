#pragma once
// One force pass + velocity-Verlet step for one composed contact law. Every
// combination of the scene's law choices is its own instantiation of Engine<Law>;
// the run holds it behind EngineBase, so the dispatch is one virtual call per step
// and the pair loop has no flags and no virtual calls.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "contact/contact_law.hpp"
#include "core/system.hpp"
#include "geometry/contact_geometry.hpp"
#include "neighbors/verlet_list.hpp"

namespace dem {

struct ContactRecord {
  std::int64_t i, j;  // particle ids; j < 0 for a wall: -1 bottom, -2 top, -3 die
  Real fn, ft, overlap;
};

class EngineBase {
 public:
  virtual ~EngineBase() = default;
  /// Forces on every particle for the current positions (start of a stage).
  virtual void prime(System& s, Real dt) = 0;
  /// One velocity-Verlet step.
  virtual void step(System& s, Real dt) = 0;
  /// Energies and counts of the current state. Pure: evaluates the laws on
  /// copies of the histories, so sampling never changes the trajectory.
  virtual Observables observe(const System& s) = 0;
  /// Contacts as of the last observe().
  virtual std::vector<ContactRecord> contacts(const System& s) const = 0;
  /// Inverse masses changed (a stage with another mass scaling).
  virtual void masses_changed(const System& s) = 0;
  virtual bool integrates_rotation() const = 0;
  virtual std::string law_name() const = 0;
  virtual long list_builds() const = 0;
  virtual std::size_t list_pairs() const = 0;
};

template <class Law>
class Engine final : public EngineBase {
 public:
  using History = typename Law::History;
  using Params = typename Law::Params;

  Engine(Params pp, Params pw, Real skin, Real reach)
      : pp_(pp), pw_(pw), verlet_(skin, Law::kReachesBeyondContact ? reach : 0.0) {}

  bool integrates_rotation() const override { return Law::kTorque; }
  std::string law_name() const override { return Law::name(); }
  long list_builds() const override { return verlet_.builds(); }
  std::size_t list_pairs() const override { return list_.size(); }
  void masses_changed(const System& s) override { VerletList::refresh_masses(s.p, list_); }

  void prime(System& s, Real dt) override {
    ensure_sizes(s);
    forces(s, dt);
  }

  void step(System& s, Real dt) override {
    if (s.local_damping > 0)
      step_impl<true>(s, dt);
    else
      step_impl<false>(s, dt);
  }

  std::vector<ContactRecord> contacts(const System& s) const override {
    std::vector<ContactRecord> out;
    for (std::size_t k = 0; k < list_.size(); ++k)
      if (active_[k])
        out.push_back({s.p.id[list_.i[k]], s.p.id[list_.j[k]], obs_fn_[k], obs_ft_[k], obs_ov_[k]});
    for (int w = 0; w < Walls::kCount; ++w)
      for (std::size_t i = 0; i < s.p.size(); ++i)
        if (wall_active_[w][i])
          out.push_back({s.p.id[i], -1 - w, wall_fn_[w][i], wall_ft_[w][i], wall_ov_[w][i]});
    return out;
  }

 private:
  template <bool kDamp>
  void step_impl(System& s, Real dt) {
    Particles& p = s.p;
    const std::size_t n = p.size();
    const Real h = 0.5 * dt;
    const Real alpha = s.local_damping;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += h * p.inv_m[i] * damped<kDamp>(p.f[i], p.v[i], alpha);
      p.x[i] += dt * p.v[i];
      if constexpr (Law::kTorque) p.w[i] += h * p.inv_I[i] * damped<kDamp>(p.t[i], p.w[i], alpha);
    }
    s.walls.top_z += s.walls.top_vz * dt;
    forces(s, dt);
    int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += h * p.inv_m[i] * damped<kDamp>(p.f[i], p.v[i], alpha);
      if constexpr (Law::kTorque) p.w[i] += h * p.inv_I[i] * damped<kDamp>(p.t[i], p.w[i], alpha);
      bad |= !(p.v[i].norm() * dt < 0.2 * p.r[i]);  // also catches NaN
    }
    s.time += dt;
    ++s.step;
    if (bad) report_instability(s, dt);
  }

  template <bool kDamp>
  static Vec3 damped(const Vec3& f, const Vec3& v, Real alpha) {
    if constexpr (!kDamp) {
      return f;
    } else {
      // Cundall's local damping: -alpha |F_k| sign(v_k), componentwise
      Vec3 out;
      for (int k = 0; k < 3; ++k)
        out[k] = f[k] - alpha * std::abs(f[k]) * (v[k] > 0 ? 1.0 : (v[k] < 0 ? -1.0 : 0.0));
      return out;
    }
  }

  [[noreturn]] void report_instability(const System& s, Real dt) const {
    const Particles& p = s.p;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Real dx = p.v[i].norm() * dt;
      if (!(dx < 0.2 * p.r[i]))
        throw InstabilityError(fmt::format(
            "numerical instability at step {} (t = {:.6g} s, dt = {:.6g} s): particle id {} "
            "moved {:.4g} m in one step (> 0.2 of its radius {:.4g} m); |v| = {:.6g} m/s, "
            "|F| = {:.6g} N, position ({:.6g}, {:.6g}, {:.6g}) m",
            s.step, s.time, dt, p.id[i], dx, p.r[i], p.v[i].norm(), p.f[i].norm(), p.x[i].x(),
            p.x[i].y(), p.x[i].z()));
    }
    throw InstabilityError(fmt::format("numerical instability at step {}", s.step));
  }

  void ensure_sizes(const System& s) {
    const std::size_t n = s.p.size();
    for (int w = 0; w < Walls::kCount; ++w) {
      wall_hist_[w].resize(n);
      wall_active_[w].resize(n, 0);
      wall_f_[w].resize(n, Vec3::Zero());
      wall_fn_[w].resize(n, 0);
      wall_ft_[w].resize(n, 0);
      wall_ov_[w].resize(n, 0);
      wall_e_[w].resize(n, 0);
    }
  }

  static std::uint64_t key(std::int64_t a, std::int64_t b) {
    const auto lo = static_cast<std::uint64_t>(std::min(a, b));
    const auto hi = static_cast<std::uint64_t>(std::max(a, b));
    return (lo << 32) | hi;
  }

  /// Rebuild the list; histories follow their pairs through the re-sort.
  void rebuild(System& s) {
    Particles& p = s.p;
    std::vector<std::pair<std::uint64_t, Index>> old;
    for (std::size_t k = 0; k < list_.size(); ++k)
      if (active_[k]) old.emplace_back(key(p.id[list_.i[k]], p.id[list_.j[k]]), Index(k));
    std::sort(old.begin(), old.end());
    std::vector<History> old_hist = std::move(hist_);
    const std::vector<Index> order = verlet_.build(p, list_);
    for (int w = 0; w < Walls::kCount; ++w) {
      permute(wall_hist_[w], order);
      permute(wall_active_[w], order);
    }
    const std::size_t np = list_.size();
    hist_.assign(np, History{});
    active_.assign(np, 0);
    fpair_.resize(np);
    if constexpr (Law::kTorque) {
      tipair_.resize(np);
      tjpair_.resize(np);
    }
    obs_fn_.assign(np, 0);
    obs_ft_.assign(np, 0);
    obs_ov_.assign(np, 0);
    obs_e_.assign(np, 0);
    if (old.empty()) return;
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < np; ++k) {
      const std::uint64_t kk = key(p.id[list_.i[k]], p.id[list_.j[k]]);
      auto it = std::lower_bound(old.begin(), old.end(), std::make_pair(kk, Index(-1)));
      if (it != old.end() && it->first == kk) {
        hist_[k] = old_hist[it->second];
        active_[k] = 1;
      }
    }
  }

  template <class T>
  static void permute(std::vector<T>& a, const std::vector<Index>& order) {
    std::vector<T> b(a.size());
    for (std::size_t k = 0; k < order.size(); ++k) b[k] = a[order[k]];
    a.swap(b);
  }

  void forces(System& s, Real dt) {
    if (list_.size() == 0 && !built_once_) {
      built_once_ = true;
      rebuild(s);
    } else if (verlet_.needs_rebuild(s.p)) {
      rebuild(s);
    }
    pair_pass(s, dt);
    gather(s, dt);
    wall_loads(s);
  }

  void pair_pass(System& s, Real dt) {
    const Particles& p = s.p;
    const std::size_t np = list_.size();
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < np; ++k) {
      const Index a = list_.i[k], b = list_.j[k];
      const Vec3 d = p.x[b] - p.x[a];
      const Real rs = list_.rsum[k];
      if (d.squaredNorm() >= rs * rs) {
        if (active_[k]) {
          hist_[k] = History{};
          active_[k] = 0;
        }
        fpair_[k].setZero();
        if constexpr (Law::kTorque) {
          tipair_[k].setZero();
          tjpair_[k].setZero();
        }
        continue;
      }
      const ContactGeometry g = sphere_sphere(p.x[a], p.x[b], p.r[a], p.r[b], p.v[a], p.v[b],
                                              p.w[a], p.w[b], 1.0 / list_.inv_msum[k]);
      const PairForce pf = Law::eval(g, pp_, hist_[k], dt);
      active_[k] = 1;
      fpair_[k] = pf.f;
      if constexpr (Law::kTorque) {
        tipair_[k] = pf.ti;
        tjpair_[k] = pf.tj;
      }
    }
  }

  ContactGeometry wall_geometry(const System& s, int w, std::size_t i) const {
    const Particles& p = s.p;
    const Walls& wl = s.walls;
    if (w == Walls::kDie)
      return sphere_inner_cylinder(wl.die_radius, p.x[i], p.r[i], p.v[i], p.w[i], 1.0 / p.inv_m[i]);
    return sphere_plane(w == Walls::kBottom ? wl.bottom_z : wl.top_z, w == Walls::kBottom, p.x[i],
                        p.r[i], p.v[i], p.w[i], w == Walls::kTop ? wl.top_vz : 0.0,
                        1.0 / p.inv_m[i]);
  }

  void gather(System& s, Real dt) {
    Particles& p = s.p;
    const Walls& wl = s.walls;
    const std::size_t n = p.size();
    const Vec3 g = s.gravity;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 f = p.m[i] * g;
      Vec3 t = Vec3::Zero();
      for (Index k = list_.first_start[i]; k < list_.first_start[i + 1]; ++k) {
        f += fpair_[k];
        if constexpr (Law::kTorque) t += tipair_[k];
      }
      for (Index q = list_.second_start[i]; q < list_.second_start[i + 1]; ++q) {
        const Index k = list_.second_pair[q];
        f -= fpair_[k];
        if constexpr (Law::kTorque) t += tjpair_[k];
      }
      for (int w = 0; w < Walls::kCount; ++w) {
        if (!wl.active[w]) {
          wall_f_[w][i].setZero();
          wall_active_[w][i] = 0;
          continue;
        }
        const ContactGeometry cg = wall_geometry(s, w, i);
        if (cg.delta <= 0) {
          if (wall_active_[w][i]) {
            wall_hist_[w][i] = History{};
            wall_active_[w][i] = 0;
          }
          wall_f_[w][i].setZero();
          continue;
        }
        const PairForce pf = Law::eval(cg, pw_, wall_hist_[w][i], dt);
        wall_active_[w][i] = 1;
        wall_f_[w][i] = pf.f;
        f += pf.f;
        if constexpr (Law::kTorque) t += pf.ti;
      }
      p.f[i] = f;
      p.t[i] = t;
    }
  }

  void wall_loads(System& s) {
    const Particles& p = s.p;
    const std::size_t n = p.size();
    struct Acc {
      Real top = 0, bottom = 0, radial = 0, axial = 0;
      long nt = 0, nb = 0, nd = 0;
      Acc& operator+=(const Acc& o) {
        top += o.top; bottom += o.bottom; radial += o.radial; axial += o.axial;
        nt += o.nt; nb += o.nb; nd += o.nd;
        return *this;
      }
    };
    const Acc a = blocked_sum<Acc>(n, [&](std::size_t i) {
      Acc r;
      // force on a wall = - force the wall exerts on the particle
      r.bottom = wall_f_[Walls::kBottom][i].z();
      r.top = -wall_f_[Walls::kTop][i].z();
      const Vec3& fd = wall_f_[Walls::kDie][i];
      const Real rho = std::hypot(p.x[i].x(), p.x[i].y());
      if (rho > 0) r.radial = -(fd.x() * p.x[i].x() + fd.y() * p.x[i].y()) / rho;
      r.axial = fd.z();
      r.nb = wall_active_[Walls::kBottom][i];
      r.nt = wall_active_[Walls::kTop][i];
      r.nd = wall_active_[Walls::kDie][i];
      return r;
    });
    s.loads = {a.top, a.bottom, a.radial, a.axial, a.nt, a.nb, a.nd};
  }

  Observables observe(const System& s) override {
    const Particles& p = s.p;
    const std::size_t np = list_.size(), n = p.size();
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < np; ++k) {
      obs_fn_[k] = obs_ft_[k] = obs_ov_[k] = obs_e_[k] = 0;
      if (!active_[k]) continue;
      const Index a = list_.i[k], b = list_.j[k];
      const ContactGeometry g = sphere_sphere(p.x[a], p.x[b], p.r[a], p.r[b], p.v[a], p.v[b],
                                              p.w[a], p.w[b], 1.0 / list_.inv_msum[k]);
      History copy = hist_[k];
      const PairForce pf = Law::eval(g, pp_, copy, 0.0);
      obs_fn_[k] = pf.fn;
      obs_ft_[k] = pf.ft;
      obs_ov_[k] = g.delta;
      obs_e_[k] = pf.energy;
    }
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      for (int w = 0; w < Walls::kCount; ++w) {
        wall_fn_[w][i] = wall_ft_[w][i] = wall_ov_[w][i] = wall_e_[w][i] = 0;
        if (!wall_active_[w][i]) continue;
        const ContactGeometry g = wall_geometry(s, w, i);
        History copy = wall_hist_[w][i];
        const PairForce pf = Law::eval(g, pw_, copy, 0.0);
        wall_fn_[w][i] = pf.fn;
        wall_ft_[w][i] = pf.ft;
        wall_ov_[w][i] = g.delta;
        wall_e_[w][i] = pf.energy;
      }
    Observables o;
    o.elastic_energy = blocked_sum<Real>(np, [&](std::size_t k) { return obs_e_[k]; }) +
                       blocked_sum<Real>(n, [&](std::size_t i) {
                         return wall_e_[0][i] + wall_e_[1][i] + wall_e_[2][i];
                       });
    o.kinetic_energy = blocked_sum<Real>(n, [&](std::size_t i) {
      Real e = 0.5 * p.v[i].squaredNorm() / p.inv_m[i];
      if constexpr (Law::kTorque) e += 0.5 * p.w[i].squaredNorm() / p.inv_I[i];
      return e;
    });
    o.n_contacts = blocked_sum<long>(np, [&](std::size_t k) { return long(active_[k]); });
    o.n_wall_contacts = s.loads.n_top + s.loads.n_bottom + s.loads.n_die;
    return o;
  }

  Params pp_, pw_;
  VerletList verlet_;
  PairList list_;
  bool built_once_ = false;
  std::vector<History> hist_;
  std::vector<std::uint8_t> active_;
  std::vector<Vec3> fpair_, tipair_, tjpair_;
  std::vector<Real> obs_fn_, obs_ft_, obs_ov_, obs_e_;
  std::vector<History> wall_hist_[Walls::kCount];
  std::vector<std::uint8_t> wall_active_[Walls::kCount];
  std::vector<Vec3> wall_f_[Walls::kCount];
  std::vector<Real> wall_fn_[Walls::kCount], wall_ft_[Walls::kCount], wall_ov_[Walls::kCount],
      wall_e_[Walls::kCount];
};

}  // namespace dem
