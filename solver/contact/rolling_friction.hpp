#pragma once
// Rolling resistance, two forms a scene can choose:
//  * RollingConstantTorque, the paper's form (Zhou et al. 1999):
//      M_r,i = - mu_r R_i |F_n| w_i / |w_i|   (and the same with R_j, w_j on j),
//    discontinuous at w = 0. Regularised at the particle: the summed rolling moment
//    on a particle is capped at I_i |w_i| / dt, so it can stop a rotation within a
//    step but never reverse it (no chatter at rest). A contact's moment is zero
//    when |w| = 0 exactly (no 0/0).
//  * RollingEpsd, the elastic-plastic spring-dashpot of Ai et al. (2011), type C,
//    without the dashpot: M += -k_r w_rel,t dt, k_r = 2.25 k_n mu_r^2 R*^2 with
//    k_n = 2 E* a, |M| capped at mu_r R* |F_n|; +M on i, -M on j.
#include <cmath>

#include "contact/normal_hertz.hpp"
#include "contact/tangential_mindlin_deresiewicz.hpp"

namespace dem {

struct RollingParams {
  Real mu_r;    // [-]
  Real e_star;  // for the EPSD spring [Pa]
  static RollingParams make(const InteractionSpec& s) { return {s.mu_roll, s.e_star}; }
};

struct RollingMoments {
  Vec3 mi, mj;
};

struct RollingConstantTorque {
  static constexpr bool kEnabled = true;
  static constexpr bool kParticleCap = true;
  static constexpr const char* kName = "constant_torque";
  using Params = RollingParams;
  struct History {};

  static RollingMoments eval(const ContactGeometry& g, const Params& p, History&,
                             const NormalResult& nr, Real) {
    auto one = [&](const Vec3& w, Real r) -> Vec3 {
      const Real n2 = w.squaredNorm();
      if (n2 == 0 || r == 0) return Vec3::Zero();
      return (-p.mu_r * r * nr.fn / std::sqrt(n2)) * w;
    };
    return {one(g.wi, g.ri), one(g.wj, g.rj)};
  }

  /// Particle-level cap: |M_roll| <= I |w| / dt, M_roll antiparallel to w.
  static Vec3 limit(const Vec3& m, const Vec3& w, Real inv_I, Real dt) {
    const Real cap = std::sqrt(w.squaredNorm()) / (inv_I * dt);
    const Real n = m.norm();
    return n > cap ? Vec3(m * (cap / n)) : m;
  }

};

struct RollingEpsd {
  static constexpr bool kEnabled = true;
  static constexpr bool kParticleCap = false;
  static constexpr const char* kName = "epsd";
  using Params = RollingParams;
  struct History {
    Vec3 m = Vec3::Zero();  // spring moment on i [N m]
  };

  static RollingMoments eval(const ContactGeometry& g, const Params& p, History& h,
                             const NormalResult& nr, Real dt) {
    const Vec3 wr = g.wi - g.wj;
    const Vec3 wt = wr - wr.dot(g.n) * g.n;  // twist does not roll
    const Real kr = 2.25 * (2.0 * p.e_star * nr.a) * p.mu_r * p.mu_r * g.r_star * g.r_star;
    Vec3 m = detail::rotate_into_plane(h.m, g.n) - kr * dt * wt;
    const Real cap = p.mu_r * g.r_star * nr.fn;
    const Real n2 = m.squaredNorm();
    if (n2 > cap * cap) m *= cap / std::sqrt(n2);
    h.m = m;
    return {m, -m};
  }

  static Vec3 limit(const Vec3& m, const Vec3&, Real, Real) { return m; }
};

}  // namespace dem
