#include "bonds/parallel_bond.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "contact/tangential_mindlin_deresiewicz.hpp"  // detail::rotate_into_plane
#include "core/team.hpp"
#include "simd/bond_kernels.hpp"
#include "simd/dispatch.hpp"

namespace dem {

void BondSet::add(const Particles& p, Index a, Index b, Real rb) {
  a_.push_back(a);
  b_.push_back(b);
  id_a_.push_back(p.id[a]);
  id_b_.push_back(p.id[b]);
  rb_.push_back(rb);
  l0_.push_back((p.x[b] - p.x[a]).norm());
  fn_.push_back(0);
  mt_.push_back(0);
  fs_.push_back(Vec3::Zero());
  mb_.push_back(Vec3::Zero());
  state_.push_back(BreakMode::Intact);
  f_.push_back(Vec3::Zero());
  ma_.push_back(Vec3::Zero());
  mb_end_.push_back(Vec3::Zero());
  sig_.push_back(0);
  tau_.push_back(0);
  now_.push_back(0);
  ++intact_;
  indexed_n_ = 0;
}

void BondSet::remap(const std::vector<Index>& order) {
  std::vector<Index> inv(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) inv[order[k]] = Index(k);
  for (std::size_t k = 0; k < a_.size(); ++k) {
    a_[k] = inv[a_[k]];
    b_[k] = inv[b_[k]];
  }
  indexed_n_ = 0;
}

void BondSet::index() {
  // n: one past the largest particle index any bond names
  std::size_t n = 0;
  for (std::size_t k = 0; k < a_.size(); ++k)
    n = std::max<std::size_t>(n, std::max(a_[k], b_[k]) + 1);
  // ends a (2k) then ends b (2k + 1) per particle, each in ascending k: the order of the sums
  start_.assign(n + 1, 0);
  for (std::size_t k = 0; k < a_.size(); ++k) {
    ++start_[a_[k] + 1];
    ++start_[b_[k] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start_[i + 1] += start_[i];
  ends_.resize(2 * a_.size());
  std::vector<Index> fill(start_.begin(), start_.end() - 1);
  for (std::size_t k = 0; k < a_.size(); ++k) ends_[fill[a_[k]]++] = Index(2 * k);
  for (std::size_t k = 0; k < b_.size(); ++k) ends_[fill[b_[k]]++] = Index(2 * k + 1);
  // the stiffnesses as the update uses them: kn = Y_b / L_0, kt = kn / psi
  kn_.resize(a_.size());
  kt_.resize(a_.size());
  for (std::size_t k = 0; k < a_.size(); ++k) {
    kn_[k] = spec_.youngs / l0_[k];
    kt_[k] = kn_[k] / spec_.stiffness_ratio;
  }
  now_.assign(a_.size(), 0);
  indexed_n_ = n;
}

bool BondSet::update_one(const Particles& p, std::size_t k, Real dt) {
  const Real sb = spec_.strength;
  const Index i = a_[k], j = b_[k];
  // End-of-step axis, and the mid-step axis: positions moved by v dt over the step (velocity
  // Verlet's drift), so the axis at mid-step is d - dt/2 (v_j - v_i). The increments are
  // taken in the mid-step frame, between two half turns of the stored vectors: a centred
  // update that keeps the loads of a rigidly turning bond and creates no energy in a spin.
  const Vec3 d = p.x[j] - p.x[i];
  const Real len = d.norm();
  const Vec3 n = d / len;
  const Vec3 dm = d - (0.5 * dt) * (p.v[j] - p.v[i]);
  const Real len_m = dm.norm();
  const Vec3 nm = dm / len_m;
  Vec3 fs = detail::rotate_into_plane(fs_.row(k), nm);
  Vec3 mb = detail::rotate_into_plane(mb_.row(k), nm);
  const Real half = 0.25 * (p.w[i] + p.w[j]).dot(nm) * dt;  // half the mean spin angle
  // A step turns a bond by a tiny angle (|w| dt ~ 1e-5): there the series are exact to rounding
  // (next terms ~ half^6/720 and half^7/5040 < 1e-20) and save a sine and a cosine per bond.
  Real c, sn;
  if (std::abs(half) < 1e-3) {
    const Real h2 = half * half;
    c = 1 - h2 * (0.5 - h2 * (1.0 / 24));
    sn = half * (1 - h2 * (1.0 / 6 - h2 * (1.0 / 120)));
  } else {
    c = std::cos(half);
    sn = std::sin(half);
  }
  auto spin = [&](Vec3& v) { v = c * v + sn * nm.cross(v); };
  if (half != 0) {
    spin(fs);
    spin(mb);
  }
  const Vec3 vrel = p.v[i] - p.v[j] + (p.w[i] + p.w[j]).cross(0.5 * len_m * nm);
  const Real vn = vrel.dot(nm);
  const Vec3 vs = vrel - vn * nm;
  const Vec3 wrel = p.w[i] - p.w[j];
  const Real wn = wrel.dot(nm);
  const Vec3 wt = wrel - wn * nm;
  const Real r = rb_[k], r2 = r * r;
  const Real area = kPi * r2, inertia = 0.25 * kPi * r2 * r2, polar = 2 * inertia;
  const Real kn = kn_[k], kt = kt_[k];
  Real fn = fn_[k] + kn * area * vn * dt;
  fs -= kt * area * vs * dt;
  const Real mt = mt_[k] - kt * polar * wn * dt;
  mb -= kn * inertia * wt * dt;
  if (half != 0) {
    spin(fs);
    spin(mb);
  }
  fs = detail::rotate_into_plane(fs, n);
  mb = detail::rotate_into_plane(mb, n);
  const Real sigma = -fn / area + mb.norm() * r / inertia;
  const Real shear = fs.norm() / area + std::abs(mt) * r / polar;
  if (sigma >= sb || shear >= sb) {
    state_[k] = sigma >= shear ? BreakMode::Tension : BreakMode::Shear;
    now_[k] = 1;
    sig_[k] = sigma;
    tau_[k] = shear;
    fn_[k] = mt_[k] = 0;
    fs_.set(k, Vec3::Zero());
    mb_.set(k, Vec3::Zero());
    f_[k] = ma_[k] = mb_end_[k] = Vec3::Zero();
    return true;
  }
  fn_[k] = fn;
  fs_.set(k, fs);
  mt_[k] = mt;
  mb_.set(k, mb);
  const Vec3 lever = (0.5 * len) * n.cross(fs);
  const Vec3 m = mt * n + mb;
  f_[k] = fs - fn * n;
  ma_[k] = m + lever;
  mb_end_[k] = lever - m;
  return false;
}

void BondSet::apply(Particles& p, Real dt, Real time, long step, Real top_z) {
  const std::size_t nb = a_.size();
  if (nb == 0) return;
  if (indexed_n_ == 0) index();
  const bool lanes = simd::lanes();
  simd::BondArrays arr{a_.data(), b_.data(), rb_.data(), kn_.data(), kt_.data(), fn_.data(), mt_.data(),
                       {fs_.c[0].data(), fs_.c[1].data(), fs_.c[2].data()},
                       {mb_.c[0].data(), mb_.c[1].data(), mb_.c[2].data()},
                       reinterpret_cast<std::uint8_t*>(state_.data()), now_.data(), sig_.data(), tau_.data(),
                       f_[0].data(), ma_[0].data(), mb_end_[0].data()};
  static_assert(sizeof(Vec3) == 3 * sizeof(Real) && sizeof(BreakMode) == 1, "the kernels' layout");
  const double* x = p.x[0].data();
  const double* v = p.v[0].data();
  const double* w = p.w[0].data();
  if (defer_.size() < nb) defer_.resize(nb);
  int any_broke = 0;
  // Each thread takes a block of whole batches of kMaxWidth bonds (the last block the rest):
  // every bond is updated alone, so the split changes no bit.
  team([&](std::size_t t, std::size_t nt) {
    const std::size_t batches = (nb + simd::kMaxWidth - 1) / simd::kMaxWidth;
    const std::size_t k0 = std::min(nb, batches * t / nt * simd::kMaxWidth);
    const std::size_t k1 = std::min(nb, batches * (t + 1) / nt * simd::kMaxWidth);
    bool broke = false;
    std::size_t k = k0, n_deferred = 0;
    Index* deferred = defer_.data() + k0;
    if (lanes) k = simd::bond_update(arr, x, v, w, k0, k1, dt, spec_.strength, broke, deferred, n_deferred);
    for (; k < k1; ++k)
      if (state_[k] == BreakMode::Intact) broke |= update_one(p, k, dt);
    for (std::size_t q = 0; q < n_deferred; ++q) broke |= update_one(p, std::size_t(deferred[q]), dt);
    if (broke) {
#pragma omp atomic write
      any_broke = 1;
    }
  });
  // the break log in bond order: the same with any thread count and target
  if (any_broke)
    for (std::size_t k = 0; k < nb; ++k) {
      if (!now_[k]) continue;
      now_[k] = 0;
      --intact_;
      (state_[k] == BreakMode::Tension ? n_tension_ : n_shear_)++;
      const Vec3 d = p.x[b_[k]] - p.x[a_[k]];
      const Real cz = std::min<Real>(1, std::abs(d.z()) / d.norm());
      breaks_.push_back({time, step, id_a_[k], id_b_[k], state_[k], std::acos(cz) * 180 / kPi, top_z,
                         sig_[k], tau_[k]});
    }
  const std::size_t n = std::min(indexed_n_, p.size());
  // Per particle, in one loop (one exit to predict): an end a adds F and its moment, an end b
  // subtracts F (x + (-1) y is x - y to the bit) and adds its moment.
  const Vec3* mom[2] = {ma_.data(), mb_end_.data()};
  static constexpr Real kSign[2] = {1.0, -1.0};  // a load, not a branch on the end
  parallel_for(n, [&](std::size_t i) {
    const Index q0 = start_[i], q1 = start_[i + 1];
    if (q0 == q1) return;
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (Index q = q0; q < q1; ++q) {
      const Index e = ends_[q], k = e >> 1, end = e & 1;
      f += kSign[end] * f_[k];
      t += mom[end][k];
    }
    p.f[i] += f;
    p.t[i] += t;
  });
}

Real BondSet::energy() const {
  Real e = 0;
  for (std::size_t k = 0; k < a_.size(); ++k) {
    if (state_[k] != BreakMode::Intact) continue;
    const Real r2 = rb_[k] * rb_[k];
    const Real area = kPi * r2, inertia = 0.25 * kPi * r2 * r2, polar = 2 * inertia;
    const Real kn = spec_.youngs / l0_[k], kt = kn / spec_.stiffness_ratio;
    e += 0.5 * (fn_[k] * fn_[k] / (kn * area) + fs_.row(k).squaredNorm() / (kt * area) +
                mt_[k] * mt_[k] / (kt * polar) + mb_.row(k).squaredNorm() / (kn * inertia));
  }
  return e;
}

BondStep BondSet::critical_step(const Particles& p) const {
  BondStep out;
  Real best = std::numeric_limits<Real>::infinity();
  for (std::size_t k = 0; k < a_.size(); ++k) {
    if (state_[k] != BreakMode::Intact) continue;
    const Index i = a_[k], j = b_[k];
    const Real r2 = rb_[k] * rb_[k];
    const Real area = kPi * r2, inertia = 0.25 * kPi * r2 * r2, polar = 2 * inertia;
    const Real kn = spec_.youngs / l0_[k], kt = kn / spec_.stiffness_ratio;
    const Real half = 0.5 * l0_[k];
    const Real im = p.inv_m[i] + p.inv_m[j], ii = p.inv_I[i] + p.inv_I[j];
    // each mode: sqrt(1 / (k * inverse effective inertia)); shear moves the bond centre
    // through translation and the lever L/2 of both particles' rotation
    const Real modes[4] = {1 / (kn * area * im), 1 / (kt * area * (im + half * half * ii)),
                           1 / (kn * inertia * ii), 1 / (kt * polar * ii)};
    static const char* names[4] = {"axial", "shear", "bending", "twisting"};
    for (int m = 0; m < 4; ++m) {
      const Real dt = std::sqrt(modes[m]);
      if (dt < best) {
        best = dt;
        out.mode = names[m];
      }
    }
  }
  if (best < std::numeric_limits<Real>::infinity()) out.dt = best;
  return out;
}

std::vector<BondRecord> BondSet::records(const Particles&) const {
  std::vector<BondRecord> out;
  for (std::size_t k = 0; k < a_.size(); ++k)
    if (state_[k] == BreakMode::Intact)
      out.push_back({id_a_[k], id_b_[k], rb_[k], fn_[k], fs_.row(k).norm(), std::abs(mt_[k]),
                     mb_.row(k).norm()});
  return out;
}

std::vector<int> BondSet::broken_per_particle(std::size_t n) const {
  std::vector<int> c(n, 0);
  for (std::size_t k = 0; k < a_.size(); ++k)
    if (state_[k] != BreakMode::Intact) {
      if (std::size_t(a_[k]) < n) ++c[a_[k]];
      if (std::size_t(b_[k]) < n) ++c[b_[k]];
    }
  return c;
}

}  // namespace dem
