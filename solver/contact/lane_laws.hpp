#pragma once
// Which contact laws have a lane form. Two do, each the scalar law's operations in the scalar
// order with branches as selects, checked bit for bit against the scalar law on every branch
// and every target (tests/cpp/test_lanes.cpp, test_paper_lanes.cpp):
//  * LaneKernel: Hertz + Mindlin (paper form), pairs and die (simd/kernels.cpp);
//  * BridgeLaneKernel: the paper's law, Thornton-Ning + Mindlin (paper form) + constant-torque
//    rolling (spring) + pendular bridge, pairs touching and apart and the die
//    (simd/paper_kernels.cpp); the punches and the step_cap regularisation run the scalar loops.
// A law without a lane form runs the scalar loop only.
#include "contact/contact_law.hpp"
#include "simd/dispatch.hpp"

#include <cstddef>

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

template <class Law>
struct BridgeLaneKernel {
  static constexpr bool kAvailable = false;
};

template <>
struct BridgeLaneKernel<ContactLaw<NormalThorntonNing, TangentialMindlinPaper, RollingConstantTorque, CapillaryPendular>> {
  using Law = ContactLaw<NormalThorntonNing, TangentialMindlinPaper, RollingConstantTorque, CapillaryPendular>;
  static constexpr bool kAvailable = true;
  /// The lane form is the spring regularisation's; the step cap runs the scalar loop.
  static bool usable(const Law::Params& pp) { return !pp.r.step_cap && !pp.b.wall; }
  /// The die's lane form (the wall's parameters).
  static bool usable_wall(const Law::Params& pw) { return !pw.r.step_cap && pw.b.wall; }
  static simd::PaperParams params(const Law::Params& pp) {
    return {pp.n.e_star, pp.n.p_y, pp.n.c_y, pp.n.k_fy, pp.t.mu, pp.t.g_star, pp.r.mu_r, pp.r.kappa,
            pp.b.gamma_cos, pp.b.theta, pp.b.phi, pp.b.s_min};
  }
  /// The fields of Law::History in doubles from its start.
  static simd::PaperLayout layout() {
    static_assert(sizeof(Law::History) % sizeof(double) == 0 && alignof(Law::History) == alignof(double));
    static_assert(sizeof(Law::History) == 15 * sizeof(double), "4 Thornton-Ning, 3 Mindlin, 6 rolling, 2 bridge");
    const Law::History h{};
    const char* b = reinterpret_cast<const char*>(&h);
    auto at = [&](const void* f) { return std::ptrdiff_t((reinterpret_cast<const char*>(f) - b) / sizeof(double)); };
    return {std::ptrdiff_t(sizeof(Law::History) / sizeof(double)), at(&h.n.delta_max), at(&h.n.f_max),
            at(&h.n.r_p), at(&h.n.delta_p), at(h.t.xi.data()), at(h.r.mi.data()), at(h.r.mj.data()),
            at(&h.b.volume), at(&h.b.s_rup)};
  }
};

}  // namespace dem
