#pragma once
// Which contact laws have a lane form. Two forms, each the scalar law's operations in the scalar
// order with branches as selects, checked bit for bit against the scalar law on every branch
// and every target (tests/cpp/test_lanes.cpp, test_paper_lanes.cpp):
//  * LaneKernel: Hertz + Mindlin (paper form), pairs and die (simd/kernels.cpp);
//  * BridgeLaneKernel: the paper's law, Thornton-Ning + Mindlin (paper form) + constant-torque
//    rolling (spring) + pendular bridge, pairs touching and apart and the die
//    (simd/paper_kernels.cpp); the punches and the step_cap regularisation run the scalar loops.
//    The same law with rolling off, or with EPSD rolling, and each of them without the bridge,
//    has the same lane form with its own slots; so has each with the Hertz normal (Tsuji's
//    dashpot) instead of Thornton-Ning, or with the incremental Mindlin form, but Hertz +
//    Mindlin (paper form) alone, which is LaneKernel's (kPaperLanes says which).
// A law without a lane form runs the scalar loop only.
#include "contact/contact_law.hpp"
#include "simd/dispatch.hpp"

#include <cstddef>
#include <type_traits>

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

/// The paper's law with a rolling slot of Rolling: constant torque (the spring form; its step
/// cap runs the scalar loop), EPSD or none; a bridge slot of Bridge: the pendular bridge or
/// none; and a normal slot of Normal: Thornton-Ning or Hertz. Without rolling the kernels skip
/// the rolling springs and write no moments, without the bridge they form, hold and add none,
/// with Hertz they keep no normal history: the same law less a slot, as the scalar law is.
template <class Rolling, class Bridge = CapillaryPendular, class Normal = NormalThorntonNing,
          class Tangential = TangentialMindlinPaper>
struct PaperLaneKernel {
  using Law = ContactLaw<Normal, Tangential, Rolling, Bridge>;
  static constexpr bool kAvailable = true;
  static constexpr bool kHertz = std::is_same_v<Normal, NormalHertz>;
  static_assert(kHertz || std::is_same_v<Normal, NormalThorntonNing>);
  static constexpr bool kIncremental = std::is_same_v<Tangential, TangentialMindlinIncremental>;
  static constexpr simd::PaperTangential kTangential =
      kIncremental ? simd::PaperTangential::kIncremental : simd::PaperTangential::kPaper;
  static constexpr bool kRolling = Rolling::kEnabled;
  static constexpr bool kBridge = Bridge::kEnabled;
  static constexpr bool kEpsd = std::is_same_v<Rolling, RollingEpsd>;
  static constexpr simd::PaperRolling kForm =
      !kRolling ? simd::PaperRolling::kOff : kEpsd ? simd::PaperRolling::kEpsd : simd::PaperRolling::kSpring;
  static bool step_capped(const typename Law::Params& pp) {
    if constexpr (kRolling)
      return pp.r.step_cap;
    else
      return false;
  }
  /// Whether the parameters are the wall's (the bridge's wall form); false without a bridge.
  static bool wall_form(const typename Law::Params& pp) {
    if constexpr (kBridge)
      return pp.b.wall;
    else
      return false;
  }
  /// The wall bridge's exact sphere-plate form (false without a bridge).
  static bool exact_wall(const typename Law::Params& pw) {
    if constexpr (kBridge)
      return pw.b.exact_wall;
    else
      return false;
  }
  /// The lane form is the spring regularisation's; the step cap runs the scalar loop.
  static bool usable(const typename Law::Params& pp) { return !step_capped(pp) && !wall_form(pp); }
  /// The die's lane form (the wall's parameters).
  static bool usable_wall(const typename Law::Params& pw) {
    return !step_capped(pw) && (wall_form(pw) || !kBridge);
  }
  static simd::PaperParams params(const typename Law::Params& pp) {
    double mu_r = 0, kappa = 0, gamma_cos = 0, theta = 0, phi = 0, s_min = 0;
    if constexpr (kRolling) mu_r = pp.r.mu_r, kappa = pp.r.kappa;
    if constexpr (kBridge) gamma_cos = pp.b.gamma_cos, theta = pp.b.theta, phi = pp.b.phi, s_min = pp.b.s_min;
    if constexpr (kHertz)
      return {pp.n.e_star, 0, 0, 0, pp.t.mu, pp.t.g_star, mu_r, kappa, gamma_cos, theta, phi, s_min,
              kForm, kBridge, simd::PaperNormal::kHertz, pp.n.beta, kTangential};
    else
      return {pp.n.e_star, pp.n.p_y, pp.n.c_y, pp.n.k_fy, pp.t.mu, pp.t.g_star, mu_r, kappa,
              gamma_cos, theta, phi, s_min, kForm, kBridge, simd::PaperNormal::kThorntonNing, 0, kTangential};
  }
  /// The fields of Law::History in doubles from its start; delta_max = f_max = r_p = delta_p = -1
  /// with Hertz, mi = mj = -1 without rolling, mj = -1 with EPSD (one moment, mi), volume = s_rup
  /// = -1 without the bridge.
  /// The tangential slot's stored vector: xi, or the incremental form's F_t.
  static const double* tangential_vector(const typename Law::History& h) {
    if constexpr (kIncremental)
      return h.t.ft.data();
    else
      return h.t.xi.data();
  }
  static simd::PaperLayout layout() {
    using History = typename Law::History;
    static_assert(sizeof(History) % sizeof(double) == 0 && alignof(History) == alignof(double));
    static_assert(sizeof(History) ==
                      ((kHertz ? 0 : 4) + 3 + (!kRolling ? 0 : kEpsd ? 3 : 6) + (kBridge ? 2 : 0)) * sizeof(double),
                  "4 Thornton-Ning (if any), 3 Mindlin (xi or F_t), 6 rolling springs or 3 EPSD (if any), 2 bridge (if any)");
    const History h{};
    const char* b = reinterpret_cast<const char*>(&h);
    auto at = [&](const void* f) { return std::ptrdiff_t((reinterpret_cast<const char*>(f) - b) / sizeof(double)); };
    std::ptrdiff_t delta_max = -1, f_max = -1, r_p = -1, delta_p = -1, mi = -1, mj = -1, volume = -1, s_rup = -1;
    if constexpr (!kHertz) delta_max = at(&h.n.delta_max), f_max = at(&h.n.f_max), r_p = at(&h.n.r_p),
                           delta_p = at(&h.n.delta_p);
    if constexpr (kBridge) volume = at(&h.b.volume), s_rup = at(&h.b.s_rup);
    if constexpr (kEpsd)
      mi = at(h.r.m.data());
    else if constexpr (kRolling)
      mi = at(h.r.mi.data()), mj = at(h.r.mj.data());
    return {std::ptrdiff_t(sizeof(History) / sizeof(double)), delta_max, f_max, r_p, delta_p,
            at(tangential_vector(h)), mi, mj, volume, s_rup};
  }
};

/// Whether ContactLaw<N, T, R, B> runs the paper kernels: a normal of Thornton-Ning or Hertz, the
/// tangential slot of Mindlin in either form, any rolling slot (constant torque, EPSD, none), with
/// or without the bridge; but Hertz + Mindlin (paper form) alone, LaneKernel's.
template <class N, class T, class R, class B>
constexpr bool kPaperLanes =
    (std::is_same_v<N, NormalThorntonNing> || std::is_same_v<N, NormalHertz>) &&
    (std::is_same_v<T, TangentialMindlinPaper> || std::is_same_v<T, TangentialMindlinIncremental>) &&
    (std::is_same_v<R, RollingConstantTorque> || std::is_same_v<R, RollingEpsd> || std::is_same_v<R, RollingOff>) &&
    (std::is_same_v<B, CapillaryPendular> || std::is_same_v<B, BridgeOff>) &&
    !LaneKernel<ContactLaw<N, T, R, B>>::kAvailable;

template <class N, class T, class R, class B>
struct BridgeLaneKernel<ContactLaw<N, T, R, B>>
    : std::conditional_t<kPaperLanes<N, T, R, B>, PaperLaneKernel<R, B, N, T>, BridgeLaneKernel<void>> {};

}  // namespace dem
