#include "integrate/time_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "contact/normal_hertz.hpp"

namespace dem {

CriticalStep critical_step(const Material& mat, Real r_min, Real r_max, Real s,
                           const InteractionSpec& pp, const InteractionSpec& pw,
                           Real max_overlap_ratio, bool tangential) {
  CriticalStep c;
  const Real g = shear_modulus(mat);
  c.rayleigh = kPi * r_min * std::sqrt(mat.density * s / g) / (0.1631 * mat.poisson + 0.8766);
  auto mass = [&](Real r) { return s * mat.density * 4.0 / 3.0 * kPi * r * r * r; };
  // the limiting mode of the stiffest contact, in words
  Real best = std::numeric_limits<Real>::infinity();
  std::string mode;
  auto take = [&](Real dt, const char* what) {
    if (dt < best) {
      best = dt;
      mode = what;
    }
  };
  auto pair_step = [&](Real ra, Real rb, const InteractionSpec& sp, bool wall) {
    const Real r_star = wall ? ra : ra * rb / (ra + rb);
    const Real m_star = wall ? mass(ra) : mass(ra) * mass(rb) / (mass(ra) + mass(rb));
    const Real delta = max_overlap_ratio * r_star;
    const Real kn = NormalHertz::stiffness(sp.e_star, r_star, delta);
    take(std::sqrt(m_star / kn), "sqrt(m/k) of the stiffest contact");
    if (tangential) {
      const Real kt = 8.0 * sp.g_star * std::sqrt(r_star * delta);
      take(std::sqrt(m_star / 3.5 / kt), "sqrt(m/k) of the stiffest contact mode (tangential-rotational)");
    }
    if (sp.mu_roll > 0 && !sp.roll_step_cap) {
      // a rolling spring k_r = kappa (2 E* a) mu_r^2 R^2 on a side of radius R, I = 0.4 m R^2
      // (the smaller particle; epsd's R*^2 and two inertias give a slower mode)
      const Real kr_per_r2 = sp.roll_stiffness * 2.0 * sp.e_star * std::sqrt(r_star * delta) *
                             sp.mu_roll * sp.mu_roll;
      const Real r_small = wall ? ra : std::min(ra, rb);
      take(std::sqrt(0.4 * mass(r_small) / kr_per_r2), "sqrt(I/k_r) of the rolling spring");
    }
  };
  pair_step(r_min, r_min, pp, false);
  pair_step(r_min, r_max, pp, false);
  pair_step(r_min, 0, pw, true);
  c.contact = best;
  c.dt_crit = std::min(c.rayleigh, c.contact);
  c.limiting = c.rayleigh <= c.contact ? "Rayleigh step of the smallest particle" : mode;
  return c;
}

}  // namespace dem
