#pragma once
// Thornton & Ning (1998) elastic-perfectly-plastic normal contact, no adhesion.
//   yield:      delta_y = (pi p_y / (2E*))^2 R*,  F_y = 4/3 E* sqrt(R*) delta_y^{3/2}   (eqs 9, 14, 16)
//   loading:    F = 4/3 E* sqrt(R*) delta^{3/2}               delta <  delta_y       (eq 2)
//               F = F_y + pi p_y R* (delta - delta_y)          delta >= delta_y       (eq 19)
//   unloading / reloading below delta_max (eqs 20, 21, 28, 29):
//               R_p = 4 E* a_max^3 / (3 F_max), a_max^2 = R* delta_max
//               delta_p = delta_max - (3 F_max / (4 E* sqrt(R_p)))^{2/3}
//               F = 4/3 E* sqrt(R_p) (delta - delta_p)^{3/2},  a = sqrt(R_p (delta - delta_p))
// The history is kept while the pair touches and dropped when it separates.
#include <algorithm>
#include <cmath>

#include "contact/normal_hertz.hpp"
#include "core/cbrt.hpp"

namespace dem {

struct NormalThorntonNing {
  static constexpr bool kEnabled = true;
  static constexpr const char* kName = "thornton_ning";
  struct Params {
    Real e_star;  // [Pa]
    Real p_y;     // limiting contact pressure [Pa]
    Real c_y;     // delta_y / R* = (pi p_y / (2 E*))^2 [-]
    Real k_fy;    // F_y / R*^2 = 4/3 E* c_y^{3/2} [Pa]
    static Params make(const InteractionSpec& s) {
      const Real c = std::pow(kPi * s.yield_pressure / (2 * s.e_star), 2);
      return {s.e_star, s.yield_pressure, c, 4.0 / 3.0 * s.e_star * c * std::sqrt(c)};
    }
  };
  struct History {
    Real delta_max = 0;  // largest overlap of this contact [m]
    Real f_max = 0;      // force at delta_max [N]
    Real r_p = 0;        // unloading radius of curvature; 0 = never yielded (R_p = R*) [m]
    Real delta_p = 0;    // plastic overlap [m]
  };
  /// The pair seen from its other end: the same contact (each field is a scalar of the contact).
  static void swap_ends(History&) {}

  [[gnu::always_inline]] static NormalResult eval(const ContactGeometry& g, const Params& p, History& h) {
    const Real d = g.delta, rs = g.r_star;
    if (d >= h.delta_max) {  // virgin loading
      const Real dy = p.c_y * rs;
      const Real a = std::sqrt(rs * d);
      NormalResult r;
      r.a = a;
      if (d < dy) {
        r.fn = 4.0 / 3.0 * p.e_star * a * d;
        h.r_p = 0;
        h.delta_p = 0;
        r.energy = 0.4 * r.fn * d;
      } else {
        r.fn = p.k_fy * rs * rs + kPi * p.p_y * rs * (d - dy);
        // a_max = a; the unloading curve through (delta_max, F_max)
        h.r_p = 4.0 * p.e_star * a * a * a / (3.0 * r.fn);
        const Real x = 3.0 * r.fn / (4.0 * p.e_star * std::sqrt(h.r_p));
        h.delta_p = d - dem::cbrt(x * x);
        r.energy = 0.4 * r.fn * (d - h.delta_p);
      }
      h.delta_max = d;
      h.f_max = r.fn;
      return r;
    }
    // elastic unloading / reloading on the (R_p, delta_p) Hertz curve
    const Real rp = h.r_p > 0 ? h.r_p : rs;
    const Real e = d - h.delta_p;
    if (e <= 0) return {0, 0, 0};  // inside the plastic dent: no force, no tension
    const Real a = std::sqrt(rp * e);
    const Real f = 4.0 / 3.0 * p.e_star * a * e;
    return {f, a, 0.4 * f * e};
  }

  /// Radius of the flattened contact left by the compaction: a_max = sqrt(R* delta_max),
  /// the contact radius at the largest overlap (the plastic flat of the dent).
  static Real flat_radius(const History& h, Real r_star, Real delta) {
    return std::sqrt(r_star * std::max<Real>({h.delta_max, delta, Real(0)}));
  }

  /// Stiffest tangent of the law at a given overlap: on unloading 2 E* a_max, with
  /// a_max = sqrt(R* delta) (no stiffer than Hertz at the same overlap).
  static Real stiffness(Real e_star, Real r_star, Real delta) {
    return NormalHertz::stiffness(e_star, r_star, delta);
  }

  /// Yield velocity of a normal impact, V_y = sqrt(pi^5 p_y^5 R*^3 / (30 E*^4 m*)) (eq 10).
  static Real yield_velocity(Real e_star, Real p_y, Real r_star, Real m_star) {
    return std::sqrt(std::pow(kPi, 5) * std::pow(p_y, 5) * std::pow(r_star, 3) /
                     (30.0 * std::pow(e_star, 4) * m_star));
  }

  /// Analytic coefficient of restitution (eq 44), r = V_y / V.
  static Real restitution(Real r) {
    if (r >= 1) return 1.0;
    return std::sqrt(6.0 * std::sqrt(3.0) / 5.0) * std::sqrt(1 - r * r / 6.0) *
           std::pow(r / (r + 2 * std::sqrt(6.0 / 5.0 - r * r / 5.0)), 0.25);
  }
};

}  // namespace dem
