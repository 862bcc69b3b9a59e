#pragma once
// The lane form (contact/lanes.hpp) of ContactLaw<NormalHertz, TangentialMindlinPaper>: eight
// touching pairs per call, each lane the scalar law's operations in the scalar order
// (sphere_sphere, NormalHertz::eval, rotate_into_plane, TangentialMindlinPaper::eval,
// ContactLaw::eval), branches as selects. tests/cpp/test_lanes.cpp checks the bits against the
// scalar law on every branch. A law without a lane form has LaneKernel<Law>::kAvailable false
// and runs the scalar loop only.
#include <cstdint>
#include <vector>

#include "contact/contact_law.hpp"
#include "contact/lanes.hpp"
#include "core/particles.hpp"
#include "neighbors/verlet_list.hpp"

namespace dem {

template <class Law>
struct LaneKernel {
  static constexpr bool kAvailable = false;
};

#if DEM_HAVE_LANES

template <>
struct LaneKernel<ContactLaw<NormalHertz, TangentialMindlinPaper, RollingOff, BridgeOff>> {
  using Law = ContactLaw<NormalHertz, TangentialMindlinPaper, RollingOff, BridgeOff>;
  static constexpr bool kAvailable = true;

  /// detail::rotate_into_plane, per lane.
  [[gnu::always_inline]] static lanes::V3 rotate_into_plane(const lanes::V3& s, const lanes::V3& n) {
    using namespace lanes;
    const R len2 = squared_norm(s);
    const R sn = dot(s, n);
    const V3 p = s - sn * n;
    const R x = sn * sn / len2;
    const V3 by_series = p * (splat(1) + x * (splat(0.5) + splat(0.375) * x));
    const R p2 = squared_norm(p);
    const V3 by_root = p * sqrt(len2 / p2);
    const V3 rest = select(le(p2, splat(1e-30) * len2), zero3(), by_root);
    return select(eq(len2, splat(0)), s, select(lt(x, splat(1e-5)), by_series, rest));
  }

  /// Law::eval for the touching pairs ks[0..7] of the list: their history, pair force, lever
  /// arm and contact flag, as the scalar pair pass writes them.
  /// Params: .n (NormalHertz) and .t (TangentialParams); History: the Mindlin xi alone (any
  /// law type of this physics, e.g. the benchmark's hand-written one).
  template <class Params, class History>
  [[gnu::always_inline]] static void eval8(const Index* ks, const Particles& pt, const PairList& list,
                                           const Params& pp, History* hist, Vec3* fpair, Vec3* arm,
                                           std::uint8_t* active, Real dt) {
    static_assert(sizeof(History) == sizeof(Vec3), "the history must be the Mindlin xi alone");
    using namespace lanes;
    const __m256i k = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ks));
    const __m256i ia = gather_index(list.i.data(), k), ib = gather_index(list.j.data(), k);
    // sphere_sphere
    const V3 xa = gather3(pt.x.data(), ia), xb = gather3(pt.x.data(), ib);
    const R ri = gather(pt.r.data(), ia), rj = gather(pt.r.data(), ib);
    const V3 d = xb - xa;
    const R dist = sqrt(squared_norm(d));
    const V3 n = select(gt(dist, splat(0)), V3{d.x / dist, d.y / dist, d.z / dist},
                        V3{splat(0), splat(0), splat(1)});
    const R delta = ri + rj - dist;
    const R r_star = ri * rj / (ri + rj);
    const R m_star = gather(list.m_star.data(), k);
    const V3 wa = gather3(pt.w.data(), ia), wb = gather3(pt.w.data(), ib);
    const V3 vc = (gather3(pt.v.data(), ia) - gather3(pt.v.data(), ib)) + cross(ri * wa + rj * wb, n);
    const R vn = dot(vc, n);
    const V3 vt = vc - vn * n;
    // NormalHertz::eval
    const R e_star = splat(pp.n.e_star);
    const R a = sqrt(r_star * delta);
    const R fe = splat(4.0 / 3.0) * e_star * a * delta;
    const R fd = splat(1.8257418583505538) * splat(pp.n.beta) * sqrt(splat(2.0) * e_star * a * m_star) * vn;
    const R fn = max(fe + fd, splat(0));
    // TangentialMindlinPaper::eval
    Vec3* const xi_base = reinterpret_cast<Vec3*>(hist);
    const V3 xi = rotate_into_plane(gather3(xi_base, k), n) + vt * splat(dt);
    const R fmax = splat(pp.t.mu) * fn;
    const M none = le(fmax, splat(0)) | le(a, splat(0));
    const R len2 = squared_norm(xi);
    const M zero = eq(len2, splat(0));
    const R len = sqrt(len2);
    const R u = len * (splat(16.0) * splat(pp.t.g_star) * a) / (splat(3.0) * fmax);
    const M slide = ge(u, splat(1));
    const R s = splat(1) - u;
    const R c_slide = -fmax * (splat(1) / len);
    const R c_stick = -fmax * (splat(1) - s * sqrt(s)) / len;
    const V3 xi_slide = xi * (splat(1) / u);
    const V3 ft_live = select(slide, c_slide, c_stick) * xi;
    const V3 ft = select(none | zero, zero3(), ft_live);
    const V3 xi_new = select(none, zero3(), select(M(slide & M(~zero)), xi_slide, xi));
    // ContactLaw::eval
    const V3 f = -fn * n + ft;
    scatter3(xi_base, k, xi_new);
    scatter3(fpair, k, f);
    scatter3(arm, k, cross(n, ft));
    for (int l = 0; l < kWidth; ++l) active[ks[l]] = 1;
  }
};

#endif  // DEM_HAVE_LANES

}  // namespace dem
