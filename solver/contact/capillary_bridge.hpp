#pragma once
// Pendular liquid bridges (Liu, Yang & Yu 2011 form), attractive along n.
//   particle-particle (Rabinovich et al. 2005 without the sin-term, Lambert 2008 eq 65):
//     F = 2 pi R gamma cos(theta) [1 - 1 / sqrt(1 + 2 V / (pi R S^2))],  R = 2 R_i R_j/(R_i + R_j)
//   particle-wall, as the paper writes it (small-gap sphere-plate form):
//     F = 4 pi R_i gamma cos(theta) / (1 + S sqrt(pi R_i / V))
//   or the exact sphere-plate form 4 pi R gamma cos(theta) / (1 + S/d), d = -S + sqrt(S^2 + V/(pi R)).
// S is clamped below at S_min (touching surfaces use S_min). A bridge forms when the
// surfaces touch and ruptures at S_rup = (1 + theta/2) V^{1/3} (Lian et al. 1993); it
// does not act again until they touch again.
// Volume (Shi & McCarthy 2008): each particle holds V_L = phi V_p, and a bridge takes
//   V = 1/2 V_Li [1 - sqrt(1 - R_j^2/(R_i+R_j)^2)] + 1/2 V_Lj [1 - sqrt(1 - R_i^2/(R_i+R_j)^2)],
// a wall bridge 1/2 V_Li (R_j -> infinity).
#include <algorithm>
#include <cmath>

#include "contact/normal_hertz.hpp"
#include "core/cbrt.hpp"

namespace dem {

struct CapillaryPendular {
  static constexpr bool kEnabled = true;
  static constexpr const char* kName = "pendular";
  struct Params {
    Real gamma_cos;  // [N/m]
    Real theta;      // [rad]
    Real phi;        // liquid / solid volume per particle [-]
    Real s_min;      // [m]
    bool wall;
    bool exact_wall;
    static Params make(const InteractionSpec& s) {
      return {s.gamma_cos, s.contact_angle, s.liquid_fraction, s.s_min, s.wall, s.exact_wall_bridge};
    }
  };
  struct History {
    Real volume = 0;  // liquid volume of the bridge; 0 = no bridge [m^3]
    Real s_rup = 0;   // rupture gap [m]
  };
  static void swap_ends(History&) {}  // scalars of the bridge

  static Real bridge_volume(const Params& p, Real ri, Real rj, bool wall) {
    const Real vi = p.phi * 4.0 / 3.0 * kPi * ri * ri * ri;
    if (wall) return 0.5 * vi;
    const Real vj = p.phi * 4.0 / 3.0 * kPi * rj * rj * rj;
    const Real s = ri + rj;
    return 0.5 * vi * (1 - std::sqrt(1 - rj * rj / (s * s))) +
           0.5 * vj * (1 - std::sqrt(1 - ri * ri / (s * s)));
  }

  static Real rupture_gap(const Params& p, Real volume) {
    return (1 + 0.5 * p.theta) * dem::cbrt(volume);
  }

  /// Largest rupture gap in a scene: how far the neighbour search must reach.
  static Real reach(const Params& pp, const Params& pw, Real r_max) {
    return std::max(rupture_gap(pp, bridge_volume(pp, r_max, r_max, false)),
                    rupture_gap(pw, bridge_volume(pw, r_max, 0, true)));
  }

  /// Force magnitude (attractive) at surface gap s for a bridge of volume v.
  static Real force(const Params& p, Real r_bridge, Real s, Real v) {
    s = std::max(s, p.s_min);
    if (!p.wall) {
      return 2 * kPi * r_bridge * p.gamma_cos *
             (1 - 1 / std::sqrt(1 + 2 * v / (kPi * r_bridge * s * s)));
    }
    if (p.exact_wall) {
      const Real d = -s + std::sqrt(s * s + v / (kPi * r_bridge));
      return 4 * kPi * r_bridge * p.gamma_cos / (1 + s / d);
    }
    return 4 * kPi * r_bridge * p.gamma_cos / (1 + s * std::sqrt(kPi * r_bridge / v));
  }

  /// Attractive force magnitude of the bridge; forms it when touching, ruptures it
  /// at S >= S_rup. `touching` = delta > 0.
  static Real eval(const ContactGeometry& g, const Params& p, History& h) {
    if (g.delta > 0 && h.volume == 0) {
      h.volume = bridge_volume(p, g.ri, g.rj, p.wall);
      h.s_rup = rupture_gap(p, h.volume);
    }
    if (h.volume == 0) return 0;
    const Real s = -g.delta;
    if (s >= h.s_rup) {
      h = History{};
      return 0;
    }
    return force(p, g.r_bridge, s, h.volume);
  }
};

}  // namespace dem
