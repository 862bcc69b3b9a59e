#include "integrate/time_step.hpp"

#include <algorithm>
#include <cmath>

#include "contact/normal_hertz.hpp"

namespace dem {

CriticalStep critical_step(const Material& mat, Real r_min, Real r_max, Real s,
                           const InteractionSpec& pp, const InteractionSpec& pw,
                           Real max_overlap_ratio, bool tangential) {
  CriticalStep c;
  const Real g = shear_modulus(mat);
  c.rayleigh = kPi * r_min * std::sqrt(mat.density * s / g) / (0.1631 * mat.poisson + 0.8766);
  auto mass = [&](Real r) { return s * mat.density * 4.0 / 3.0 * kPi * r * r * r; };
  auto pair_step = [&](Real ra, Real rb, const InteractionSpec& sp, bool wall) {
    const Real r_star = wall ? ra : ra * rb / (ra + rb);
    const Real m_star = wall ? mass(ra) : mass(ra) * mass(rb) / (mass(ra) + mass(rb));
    const Real delta = max_overlap_ratio * r_star;
    const Real kn = NormalHertz::stiffness(sp.e_star, r_star, delta);
    Real dt = std::sqrt(m_star / kn);
    if (tangential) {
      const Real kt = 8.0 * sp.g_star * std::sqrt(r_star * delta);
      dt = std::min(dt, std::sqrt(m_star / 3.5 / kt));
    }
    return dt;
  };
  c.contact = std::min({pair_step(r_min, r_min, pp, false), pair_step(r_min, r_max, pp, false),
                        pair_step(r_min, 0, pw, true)});
  c.dt_crit = std::min(c.rayleigh, c.contact);
  c.limiting = c.rayleigh <= c.contact ? "Rayleigh step of the smallest particle"
                                       : (tangential ? "sqrt(m/k) of the stiffest contact mode (tangential-rotational)"
                                                     : "sqrt(m/k) of the stiffest contact");
  return c;
}

}  // namespace dem
