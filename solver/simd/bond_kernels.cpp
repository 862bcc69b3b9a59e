// The parallel bonds' lane kernel of simd/bond_kernels.hpp, compiled once per x86-64 target by
// Google Highway (foreach_target.h re-includes this file) and chosen at run time with the other
// lane kernels (simd/kernels.cpp sets the target).
//
// A lane performs, per bond, exactly the IEEE operations of BondSet's scalar update
// (bonds/parallel_bond.cpp, update_one) in the same order: -ffp-contract=off keeps products and
// sums apart, sqrt and division are correctly rounded on every target, and each branch is
// computed on both sides and selected. The rare branches run only when a lane takes them: the
// root of rotate_into_plane (an axis turned by more than ~0.2 degrees in a step) and a break. A
// batch with a half turn of 1e-3 rad or more (std::cos and std::sin) goes back to the caller's
// scalar update whole: a call in the loop would make every vector register spill around it.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "simd/bond_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cstring>

#include "simd/bond_kernels.hpp"
#include "simd/dispatch.hpp"
#include "simd/lanes-inl.hpp"

HWY_BEFORE_NAMESPACE();
namespace dem::simd::HWY_NAMESPACE {
namespace {

HWY_INLINE V3 operator/(const V3& a, V s) { return {a.x / s, a.y / s, a.z / s}; }
HWY_INLINE V3 load3(double* const c[3], std::size_t k) {
  return {hn::LoadU(D(), c[0] + k), hn::LoadU(D(), c[1] + k), hn::LoadU(D(), c[2] + k)};
}
HWY_INLINE void store3(const V3& v, double* const c[3], std::size_t k) {
  hn::StoreU(v.x, D(), c[0] + k);
  hn::StoreU(v.y, D(), c[1] + k);
  hn::StoreU(v.z, D(), c[2] + k);
}

/// v turned by the half angle (c = cos, sn = sin) about nm: c v + sn nm x v.
HWY_INLINE V3 spin(V c, V sn, const V3& nm, const V3& v) { return c * v + sn * cross(nm, v); }

/// The first part of a batch's update, the geometry: the end-of-step axis n and length, the
/// mid-step axis nm, the half turn and the relative velocities, stored to g (kGeo rows of kN
/// lanes); false where a half turn needs std::cos and std::sin.
constexpr std::size_t kGeo = 14;
HWY_INLINE bool geometry(const BondArrays& b, const double* xp, const double* vp, const double* wp,
                         std::size_t k, M live, V dts, V half_dt, double* HWY_RESTRICT g) {
  const Index* ia = b.a + k;
  const Index* ib = b.b + k;
  const V3 xi = load_idx3(xp, ia), xj = load_idx3(xp, ib);
  const V3 vi = load_idx3(vp, ia), vj = load_idx3(vp, ib);
  const V3 wi = load_idx3(wp, ia), wj = load_idx3(wp, ib);
  // end-of-step and mid-step axes
  const V3 d = xj - xi;
  const V len = hn::Sqrt(squared_norm(d));
  const V3 n = d / len;
  const V3 dm = d - half_dt * (vj - vi);
  const V len_m = hn::Sqrt(squared_norm(dm));
  const V3 nm = dm / len_m;
  const V3 wsum = wi + wj;
  const V half = splat(0.25) * dot(wsum, nm) * dts;
  const M series = hn::Lt(hn::Abs(half), splat(1e-3));
  if (!hn::AllTrue(D(), hn::Or(series, hn::Not(live)))) return false;  // a turn of 1e-3 rad or more
  const V3 vrel = (vi - vj) + cross(wsum, (splat(0.5) * len_m) * nm);
  const V3 wrel = wi - wj;
  const V rows[kGeo] = {n.x, n.y, n.z, len, nm.x, nm.y, nm.z, half, vrel.x, vrel.y, vrel.z, wrel.x, wrel.y, wrel.z};
  for (std::size_t r = 0; r < kGeo; ++r) hn::Store(rows[r], D(), g + r * kN);
  return true;
}

/// The rest of the update of one batch of bonds k..k+kN-1 from its geometry (g): the intact
/// ones (live) written, the others written zero (they are zero already).
HWY_INLINE void update_batch(const BondArrays& b, std::size_t k, M live, bool all_live, V dts,
                             const double* HWY_RESTRICT g) {
  auto row = [&](std::size_t r) { return hn::Load(D(), g + r * kN); };
  const V3 n{row(0), row(1), row(2)};
  const V len = row(3);
  const V3 nm{row(4), row(5), row(6)};
  const V half = row(7);
  const V3 vrel{row(8), row(9), row(10)};
  const V3 wrel{row(11), row(12), row(13)};
  V3 fs = rotate_into_plane(load3(b.fs, k), nm);
  V3 mb = rotate_into_plane(load3(b.mb, k), nm);
  const V h2 = half * half;
  const V c = splat(1) - h2 * (splat(0.5) - h2 * splat(1.0 / 24));
  const V sn = half * (splat(1) - h2 * (splat(1.0 / 6) - h2 * splat(1.0 / 120)));
  // no turn where half = 0 (c v + 0 nm x v would turn a -0 into +0)
  const M turn = hn::Ne(half, zero());
  const bool all_turn = hn::AllTrue(D(), turn);
  fs = all_turn ? spin(c, sn, nm, fs) : select(turn, spin(c, sn, nm, fs), fs);
  mb = all_turn ? spin(c, sn, nm, mb) : select(turn, spin(c, sn, nm, mb), mb);
  // increments in the mid-step frame
  const V vn = dot(vrel, nm);
  const V3 vs = vrel - vn * nm;
  const V wn = dot(wrel, nm);
  const V3 wt = wrel - wn * nm;
  const V r = hn::LoadU(D(), b.r + k), r2 = r * r;
  const V area = splat(kPi) * r2, inertia = splat(0.25 * kPi) * r2 * r2, polar = splat(2) * inertia;
  const V kn = hn::LoadU(D(), b.kn + k), kt = hn::LoadU(D(), b.kt + k);
  const V fn = hn::LoadU(D(), b.fn + k) + kn * area * vn * dts;
  fs = fs - kt * area * vs * dts;
  const V mt = hn::LoadU(D(), b.mt + k) - kt * polar * wn * dts;
  mb = mb - kn * inertia * wt * dts;
  fs = all_turn ? spin(c, sn, nm, fs) : select(turn, spin(c, sn, nm, fs), fs);
  mb = all_turn ? spin(c, sn, nm, mb) : select(turn, spin(c, sn, nm, mb), mb);
  fs = rotate_into_plane(fs, n);
  mb = rotate_into_plane(mb, n);
  const V3 lever = (splat(0.5) * len) * cross(n, fs);
  const V3 m = mt * n + mb;
  const V3 f = fs - fn * n, ma = m + lever, mbe = lever - m;
  if (all_live) {
    hn::StoreU(fn, D(), b.fn + k);
    hn::StoreU(mt, D(), b.mt + k);
    store3(fs, b.fs, k);
    store3(mb, b.mb, k);
    store_rows(f, b.f + 3 * k);
    store_rows(ma, b.ma + 3 * k);
    store_rows(mbe, b.mb_end + 3 * k);
  } else {
    hn::StoreU(select(live, fn, zero()), D(), b.fn + k);
    hn::StoreU(select(live, mt, zero()), D(), b.mt + k);
    store3(select(live, fs, zero3()), b.fs, k);
    store3(select(live, mb, zero3()), b.mb, k);
    store_rows(select(live, f, zero3()), b.f + 3 * k);
    store_rows(select(live, ma, zero3()), b.ma + 3 * k);
    store_rows(select(live, mbe, zero3()), b.mb_end + 3 * k);
  }
}

/// The failure check of a batch just updated, on the loads it stored (the operations of the
/// scalar check on the values it reads back): a bond over its strength in tension (sigma) or
/// shear (tau) breaks, its mode the larger one, its loads and action zeroed (`broke` set).
HWY_INLINE void check_batch(const BondArrays& b, std::size_t k, M live, V sb, bool& broke) {
  const V r = hn::LoadU(D(), b.r + k), r2 = r * r;
  const V area = splat(kPi) * r2, inertia = splat(0.25 * kPi) * r2 * r2, polar = splat(2) * inertia;
  const V fn = hn::LoadU(D(), b.fn + k), mt = hn::LoadU(D(), b.mt + k);
  const V3 fs = load3(b.fs, k), mb = load3(b.mb, k);
  const V sigma = hn::Neg(fn) / area + hn::Sqrt(squared_norm(mb)) * r / inertia;
  const V shear = hn::Sqrt(squared_norm(fs)) / area + hn::Abs(mt) * r / polar;
  const M brk = hn::And(live, hn::Or(hn::Ge(sigma, sb), hn::Ge(shear, sb)));
  if (HWY_LIKELY(hn::AllFalse(D(), brk))) return;
  broke = true;
  HWY_ALIGN double sg[kN], ta[kN];
  hn::Store(sigma, D(), sg);
  hn::Store(shear, D(), ta);
  const unsigned mask = bits(brk);
  for (std::size_t l = 0; l < kN; ++l) {
    if (!((mask >> l) & 1u)) continue;
    const std::size_t kk = k + l;
    b.state[kk] = sg[l] >= ta[l] ? 1 : 2;  // BreakMode::Tension : BreakMode::Shear
    b.now[kk] = 1;
    b.sig[kk] = sg[l];
    b.tau[kk] = ta[l];
    b.fn[kk] = b.mt[kk] = 0;
    for (int a = 0; a < 3; ++a) {
      b.fs[a][kk] = b.mb[a][kk] = 0;
      b.f[3 * kk + a] = b.ma[3 * kk + a] = b.mb_end[3 * kk + a] = 0;
    }
  }
}

/// Bit l set where state[l] is BreakMode::Intact (0; the others are 1 and 2), l < kN.
HWY_INLINE std::uint8_t intact_bits(const std::uint8_t* state) {
  return std::uint8_t(~nonzero_bits(state) & ((1u << kN) - 1u));
}

}  // namespace

std::size_t BondUpdate(const BondArrays& b, const double* xp, const double* vp, const double* wp,
                       std::size_t k0, std::size_t k1, double dt, double strength, bool& broke,
                       Index* deferred, std::size_t& n_deferred) {
  const V dts = splat(dt), half_dt = splat(0.5 * dt), sb = splat(strength);
  constexpr std::uint8_t kAll = std::uint8_t((1u << kN) - 1u);
  // A block of batches at a time in three parts: the geometry of each, then the rest of the
  // update, then the failure checks. Each part is a chain of roots and divisions a batch; split
  // so, the chains of consecutive batches overlap in the core (one thread: -14 % a bond-step on
  // AVX2, -9 % on AVX-512, bench_bonds). Every bond's operations and their order are unchanged.
  constexpr std::size_t kBlock = 8;
  HWY_ALIGN double geo[kBlock][kGeo * kN];
  std::size_t batch[kBlock];
  std::uint8_t live_of[kBlock];
  std::size_t k = k0;
  while (k + kN <= k1) {
    std::size_t nb = 0;
    for (; nb < kBlock && k + kN <= k1; k += kN) {
      const std::uint8_t live_bits = intact_bits(b.state + k);
      if (live_bits == 0) continue;  // every bond of the batch broken: nothing acts, nothing changes
      const M live = hn::LoadMaskBits(D(), &live_bits);
      batch[nb] = k;
      if (geometry(b, xp, vp, wp, k, live, dts, half_dt, geo[nb])) {
        live_of[nb++] = live_bits;
      } else {  // a batch the kernel leaves alone (std::cos and std::sin): the caller's scalar update
        for (std::size_t l = 0; l < kN; ++l)
          if ((live_bits >> l) & 1u) deferred[n_deferred++] = Index(k + l);
      }
    }
    for (std::size_t s = 0; s < nb; ++s) {
      const M live = hn::LoadMaskBits(D(), &live_of[s]);
      update_batch(b, batch[s], live, live_of[s] == kAll, dts, geo[s]);
    }
    for (std::size_t s = 0; s < nb; ++s) check_batch(b, batch[s], hn::LoadMaskBits(D(), &live_of[s]), sb, broke);
  }
  return k;
}

}  // namespace dem::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace dem::simd {

HWY_EXPORT(BondUpdate);

std::size_t bond_update(const BondArrays& b, const double* x, const double* v, const double* w,
                        std::size_t k0, std::size_t k1, double dt, double strength, bool& broke,
                        Index* deferred, std::size_t& n_deferred) {
  return HWY_DYNAMIC_DISPATCH(BondUpdate)(b, x, v, w, k0, k1, dt, strength, broke, deferred, n_deferred);
}

}  // namespace dem::simd
#endif  // HWY_ONCE
