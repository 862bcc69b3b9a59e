#pragma once
// Critical time step of a scene: the Rayleigh step of the smallest particle and
// sqrt(m*/k) of the stiffest interaction present, both with the mass scaling.
#include <string>

#include "contact/interaction_spec.hpp"

namespace dem {

struct CriticalStep {
  Real rayleigh = 0;  // pi R_min sqrt(rho s / G) / (0.1631 nu + 0.8766) [s]
  Real contact = 0;   // min sqrt(m*/k), k = 2 E* a at delta = max_overlap_ratio R* [s]
  Real dt_crit = 0;   // the smaller of the two [s]
  std::string limiting;  // which one limits, in words
};

/// r_min, r_max: smallest and largest radius; s: mass-scaling factor.
CriticalStep critical_step(const Material& particle, Real r_min, Real r_max, Real s,
                           const InteractionSpec& pp, const InteractionSpec& pw,
                           Real max_overlap_ratio);

}  // namespace dem
