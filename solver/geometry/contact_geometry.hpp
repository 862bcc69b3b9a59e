#pragma once
// The one geometry convention of the solver. Every law reads n, delta and the
// relative velocities from here and never recomputes them.
//
//   n      unit normal from body i to body j (for a wall: from the particle into the wall)
//   delta  overlap R_i + R_j - |x_j - x_i| (> 0 when touching), S = -delta the surface gap
//   vc     velocity of i relative to j at the contact point:
//          (v_i - v_j) + (R_i w_i + R_j w_j) x n
//   vn     vc . n = d(delta)/dt (> 0 approaching)
//   vt     vc - vn n, the sliding velocity
#include <cmath>

#include "core/types.hpp"

namespace dem {

struct ContactGeometry {
  Vec3 n;
  Real delta;
  Real r_star;  // effective radius, R_i R_j/(R_i+R_j); R_i for a wall [m]
  Real m_star;  // effective (scaled) mass, for damping [kg]
  Real ri;      // lever arm of i [m]
  Real rj;      // lever arm of j; 0 for a wall [m]
  Real r_bridge;  // capillary radius 2 R_i R_j/(R_i+R_j); R_i for a wall [m]
  Vec3 vc;
  Real vn;
  Vec3 vt;
  Vec3 wi;      // angular velocity of i [rad/s]
  Vec3 wj;      // angular velocity of j (zero for a wall) [rad/s]
};

/// Sphere-sphere. Coincident centres (dist = 0) get n = +z instead of 0/0.
[[gnu::always_inline]] inline ContactGeometry sphere_sphere(const Vec3& xi, const Vec3& xj, Real ri, Real rj,
                                     const Vec3& vi, const Vec3& vj, const Vec3& wi,
                                     const Vec3& wj, Real m_star) {
  ContactGeometry g;
  const Vec3 d = xj - xi;
  const Real dist = d.norm();
  g.n = dist > 0 ? Vec3(d / dist) : Vec3(0, 0, 1);
  g.delta = ri + rj - dist;
  g.r_star = ri * rj / (ri + rj);
  g.r_bridge = 2 * g.r_star;
  g.m_star = m_star;
  g.ri = ri;
  g.rj = rj;
  g.wi = wi;
  g.wj = wj;
  g.vc = (vi - vj) + (ri * wi + rj * wj).cross(g.n);
  g.vn = g.vc.dot(g.n);
  g.vt = g.vc - g.vn * g.n;
  return g;
}

/// Sphere against a wall whose contact normal (particle -> wall) and signed
/// surface gap are already known; the wall moves with velocity vw.
[[gnu::always_inline]] inline ContactGeometry sphere_wall(const Vec3& n, Real gap, Real r, const Vec3& v,
                                   const Vec3& w, const Vec3& vw, Real m) {
  ContactGeometry g;
  g.n = n;
  g.delta = -gap;
  g.r_star = r;
  g.r_bridge = r;
  g.m_star = m;
  g.ri = r;
  g.rj = 0;
  g.wi = w;
  g.wj = Vec3::Zero();
  g.vc = (v - vw) + (r * w).cross(n);
  g.vn = g.vc.dot(n);
  g.vt = g.vc - g.vn * n;
  return g;
}

/// Horizontal plane at height z0. `below` = true for a punch under the particles
/// (contact normal -z), false for one above them (+z).
[[gnu::always_inline]] inline ContactGeometry sphere_plane(Real z0, bool below, const Vec3& x, Real r, const Vec3& v,
                                    const Vec3& w, Real vz_wall, Real m) {
  const Real gap = below ? (x.z() - z0) - r : (z0 - x.z()) - r;
  const Vec3 n(0, 0, below ? -1.0 : 1.0);
  return sphere_wall(n, gap, r, v, w, Vec3(0, 0, vz_wall), m);
}

/// Inner surface of a vertical cylinder of radius rc on the z axis. A particle
/// on the axis (rho = 0) gets n = +x: it can only touch if r >= rc, which the
/// scene validation forbids.
[[gnu::always_inline]] inline ContactGeometry sphere_inner_cylinder(Real rc, const Vec3& x, Real r, const Vec3& v,
                                             const Vec3& w, Real m) {
  const Real rho = std::sqrt(x.x() * x.x() + x.y() * x.y());
  const Vec3 n = rho > 0 ? Vec3(x.x() / rho, x.y() / rho, 0) : Vec3(1, 0, 0);
  const Real gap = rc - rho - r;
  return sphere_wall(n, gap, r, v, w, Vec3::Zero(), m);
}

}  // namespace dem
