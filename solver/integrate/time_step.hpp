#pragma once
// Critical time step of a scene: the Rayleigh step of the smallest particle and
// sqrt(m*/k) of the stiffest interaction present, both with the mass scaling.
#include <string>

#include "contact/interaction_spec.hpp"

namespace dem {

struct CriticalStep {
  Real rayleigh = 0;  // pi R_min sqrt(rho s / G) / (0.1631 nu + 0.8766) [s]
  Real contact = 0;   // min sqrt(m*/k_n), with friction sqrt(m_t/k_t), with a rolling spring sqrt(I/k_r), at max_overlap_ratio [s]
  Real bond = 0;      // sqrt(m/k) of the stiffest parallel-bond mode; 0 = no bonds [s]
  Real dt_crit = 0;   // the smallest of them [s]
  std::string limiting;  // which one limits, in words
};

/// r_min, r_max: smallest and largest radius; s: mass-scaling factor. With a
/// tangential law the sliding-rolling mode counts too: stiffness k_t = 8 G* a and
/// effective inverse mass 1/m_i + 1/m_j + R_i^2/I_i + R_j^2/I_j = 3.5/m* for spheres,
/// about 1.7 times faster than the normal mode. A rolling spring (pp/pw.mu_roll > 0
/// without roll_step_cap) adds sqrt(I/k_r) of the smaller particle, k_r = kappa (2 E* a)
/// mu_r^2 R^2: ~0.34 of the normal mode's frequency at the default kappa and mu_r = 0.2.
CriticalStep critical_step(const Material& particle, Real r_min, Real r_max, Real s,
                           const InteractionSpec& pp, const InteractionSpec& pw,
                           Real max_overlap_ratio, bool tangential = true);

}  // namespace dem
