#pragma once
#include <vector>

#include "core/types.hpp"

namespace dem {

/// Particle state as a structure of arrays. Index order changes when the
/// neighbour list re-sorts particles for locality; `id` is the stable identity.
struct Particles {
  std::vector<std::int64_t> id;
  std::vector<Vec3> x;      // position [m]
  std::vector<Vec3> v;      // velocity [m/s]
  std::vector<Vec3> w;      // angular velocity [rad/s]
  std::vector<Vec3> f;      // force [N]
  std::vector<Vec3> t;      // torque [N m]
  std::vector<Real> r;      // radius [m]
  std::vector<Real> m;      // physical mass [kg] (weight uses this)
  std::vector<Real> inv_m;  // 1 / (s m), s the mass-scaling factor [1/kg]
  std::vector<Real> inv_I;  // 1 / (s 2/5 m r^2) [1/(kg m^2)]

  std::size_t size() const { return x.size(); }

  void resize(std::size_t n) {
    id.resize(n);
    x.resize(n, Vec3::Zero());
    v.resize(n, Vec3::Zero());
    w.resize(n, Vec3::Zero());
    f.resize(n, Vec3::Zero());
    t.resize(n, Vec3::Zero());
    r.resize(n, 0);
    m.resize(n, 0);
    inv_m.resize(n, 0);
    inv_I.resize(n, 0);
  }

  /// Mass and inertia from radius and density, inertia scaled by s (weight is not).
  void set_mass(Real density, Real mass_scaling) {
    for (std::size_t i = 0; i < size(); ++i) {
      m[i] = density * 4.0 / 3.0 * kPi * r[i] * r[i] * r[i];
      inv_m[i] = 1.0 / (mass_scaling * m[i]);
      inv_I[i] = 1.0 / (mass_scaling * 0.4 * m[i] * r[i] * r[i]);
    }
  }

  /// new index k takes the particle that was at old index order[k].
  void permute(const std::vector<Index>& order) {
    auto apply = [&](auto& a) {
      std::remove_reference_t<decltype(a)> b(a.size());
      for (std::size_t k = 0; k < order.size(); ++k) b[k] = a[order[k]];
      a.swap(b);
    };
    apply(id); apply(x); apply(v); apply(w); apply(f); apply(t);
    apply(r); apply(m); apply(inv_m); apply(inv_I);
  }
};

}  // namespace dem
