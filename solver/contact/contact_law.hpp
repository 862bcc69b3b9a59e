#pragma once
// The composed contact law: one type per slot (normal, tangential, rolling,
// bridge). Disabled slots are Off<> types and compile away; the scene's choice is
// turned into one instantiation by a single std::visit per force pass.
#include "contact/normal_hertz.hpp"
#include "contact/off.hpp"
#include "contact/tangential_mindlin_deresiewicz.hpp"

namespace dem {

/// What one interaction does to body i (body j gets -f; torques are separate).
struct PairForce {
  Vec3 f;    // force on i [N]
  Vec3 ti;   // torque on i [N m]
  Vec3 tj;   // torque on j [N m]
  Real fn;   // normal force magnitude [N]
  Real ft;   // tangential force magnitude [N]
  Real energy;  // elastic energy stored in the normal spring [J]
};

template <class NormalT, class TangentialT, class RollingT = RollingOff, class BridgeT = BridgeOff>
struct ContactLaw {
  using Normal = NormalT;
  using Tangential = TangentialT;
  using Rolling = RollingT;
  using Bridge = BridgeT;

  struct Params {
    typename Normal::Params n;
    [[no_unique_address]] typename Tangential::Params t;
    [[no_unique_address]] typename Rolling::Params r;
    [[no_unique_address]] typename Bridge::Params b;
  };
  static Params make(const InteractionSpec& s) {
    return {Normal::Params::make(s), Tangential::Params::make(s), Rolling::Params::make(s),
            Bridge::Params::make(s)};
  }
  struct History {
    [[no_unique_address]] typename Normal::History n;
    [[no_unique_address]] typename Tangential::History t;
    [[no_unique_address]] typename Rolling::History r;
    [[no_unique_address]] typename Bridge::History b;
  };

  /// Nothing makes torque: rotation is not integrated.
  static constexpr bool kTorque = Tangential::kEnabled || Rolling::kEnabled;
  /// Only a bridge reaches beyond contact (widens the neighbour cutoff).
  static constexpr bool kReachesBeyondContact = Bridge::kEnabled;

  static std::string name() {
    return std::string(Normal::kName) + "+" + Tangential::kName + "+" + Rolling::kName + "+" +
           Bridge::kName;
  }

  /// Called only for touching pairs (delta > 0) in this build of the slots.
  static PairForce eval(const ContactGeometry& g, const Params& p, History& h, Real dt) {
    const NormalResult nr = Normal::eval(g, p.n, h.n);
    PairForce out;
    out.fn = nr.fn;
    out.energy = nr.energy;
    out.f = -nr.fn * g.n;
    out.ft = 0;
    if constexpr (Tangential::kEnabled) {
      const Vec3 ft = Tangential::eval(g, p.t, h.t, nr, dt);
      out.f += ft;
      const Vec3 arm = g.n.cross(ft);  // lever R_i n (and -R_j n with force -ft)
      out.ti = g.ri * arm;
      out.tj = g.rj * arm;
      out.ft = ft.norm();
    } else {
      out.ti.setZero();
      out.tj.setZero();
    }
    return out;
  }
};

}  // namespace dem
