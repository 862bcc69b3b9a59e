#include "bonds/parallel_bond.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "contact/tangential_mindlin_deresiewicz.hpp"  // detail::rotate_into_plane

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
  auto csr = [&](const std::vector<Index>& end, std::vector<Index>& start, std::vector<Index>& list) {
    start.assign(n + 1, 0);
    for (Index e : end) ++start[e + 1];
    for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
    list.resize(end.size());
    std::vector<Index> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < end.size(); ++k) list[fill[end[k]]++] = Index(k);  // k ascending
  };
  csr(a_, first_, list_);
  csr(b_, second_, list2_);
  indexed_n_ = n;
}

void BondSet::apply(Particles& p, Real dt, Real time, long step, Real top_z) {
  const std::size_t nb = a_.size();
  if (nb == 0) return;
  if (indexed_n_ == 0) index();
  const Real sb = spec_.strength, psi = spec_.stiffness_ratio, yb = spec_.youngs;
  std::vector<std::uint8_t>& now = now_;
  std::vector<Real>&sig = sig_, &tau = tau_;
  now.assign(nb, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < nb; ++k) {
    if (state_[k] != BreakMode::Intact) continue;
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
    Vec3 fs = detail::rotate_into_plane(fs_[k], nm);
    Vec3 mb = detail::rotate_into_plane(mb_[k], nm);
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
    const Real kn = yb / l0_[k], kt = kn / psi;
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
      now[k] = 1;
      sig[k] = sigma;
      tau[k] = shear;
      fn_[k] = mt_[k] = 0;
      fs_[k] = mb_[k] = f_[k] = ma_[k] = mb_end_[k] = Vec3::Zero();
      continue;
    }
    fn_[k] = fn;
    fs_[k] = fs;
    mt_[k] = mt;
    mb_[k] = mb;
    const Vec3 lever = (0.5 * len) * n.cross(fs);
    const Vec3 m = mt * n + mb;
    f_[k] = fs - fn * n;
    ma_[k] = m + lever;
    mb_end_[k] = lever - m;
  }
  // the break log in bond order: the same with any thread count
  for (std::size_t k = 0; k < nb; ++k) {
    if (!now[k]) continue;
    --intact_;
    (state_[k] == BreakMode::Tension ? n_tension_ : n_shear_)++;
    const Vec3 d = p.x[b_[k]] - p.x[a_[k]];
    const Real cz = std::min<Real>(1, std::abs(d.z()) / d.norm());
    breaks_.push_back({time, step, id_a_[k], id_b_[k], state_[k], std::acos(cz) * 180 / kPi, top_z,
                       sig[k], tau[k]});
  }
  const std::size_t n = std::min(indexed_n_, p.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    if (first_[i] == first_[i + 1] && second_[i] == second_[i + 1]) continue;
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (Index q = first_[i]; q < first_[i + 1]; ++q) {
      const Index k = list_[q];
      f += f_[k];
      t += ma_[k];
    }
    for (Index q = second_[i]; q < second_[i + 1]; ++q) {
      const Index k = list2_[q];
      f -= f_[k];
      t += mb_end_[k];
    }
    p.f[i] += f;
    p.t[i] += t;
  }
}

Real BondSet::energy() const {
  Real e = 0;
  for (std::size_t k = 0; k < a_.size(); ++k) {
    if (state_[k] != BreakMode::Intact) continue;
    const Real r2 = rb_[k] * rb_[k];
    const Real area = kPi * r2, inertia = 0.25 * kPi * r2 * r2, polar = 2 * inertia;
    const Real kn = spec_.youngs / l0_[k], kt = kn / spec_.stiffness_ratio;
    e += 0.5 * (fn_[k] * fn_[k] / (kn * area) + fs_[k].squaredNorm() / (kt * area) +
                mt_[k] * mt_[k] / (kt * polar) + mb_[k].squaredNorm() / (kn * inertia));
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
      out.push_back({id_a_[k], id_b_[k], rb_[k], fn_[k], fs_[k].norm(), std::abs(mt_[k]),
                     mb_[k].norm()});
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
