#pragma once
// Which contact laws have a lane form (simd/kernels.cpp). LaneKernel<Law>::kAvailable is true
// for ContactLaw<NormalHertz, TangentialMindlinPaper> alone: its kernels are the scalar law's
// operations in the scalar order (sphere_sphere, NormalHertz::eval, rotate_into_plane,
// TangentialMindlinPaper::eval, ContactLaw::eval), branches as selects; tests/cpp/test_lanes.cpp
// checks the bits against the scalar law on every branch and every target. A law without a
// lane form runs the scalar loop only.
#include "contact/contact_law.hpp"
#include "simd/dispatch.hpp"

namespace dem {

template <class Law>
struct LaneKernel {
  static constexpr bool kAvailable = false;
};

template <>
struct LaneKernel<ContactLaw<NormalHertz, TangentialMindlinPaper, RollingOff, BridgeOff>> {
  static constexpr bool kAvailable = true;
  /// The kernels' view of the law's parameters (.n: NormalHertz, .t: TangentialParams).
  template <class Params>
  static simd::HertzMindlinParams params(const Params& pp) {
    return {pp.n.e_star, pp.n.beta, pp.t.mu, pp.t.g_star};
  }
};

}  // namespace dem
