#pragma once
// Mixed material constants of one interaction class (particle-particle or
// particle-wall), from which each law builds its own Params.
#include <cmath>

#include "core/system.hpp"

namespace dem {

struct InteractionSpec {
  Real e_star = 0;       // 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j [Pa]
  Real g_star = 0;       // 1/G* = (2-nu_i)/G_i + (2-nu_j)/G_j (Mindlin) [Pa]
  Real mu = 0;           // sliding friction [-]
  Real restitution = 1;  // Hertz dashpot restitution [-]
  // Thornton-Ning
  Real yield_pressure = 0;  // limiting contact pressure p_y [Pa]
  // rolling resistance
  Real mu_roll = 0;         // rolling friction coefficient mu_r [-]
  Real roll_stiffness = 2.25;  // rolling spring factor kappa [-]
  bool roll_step_cap = false;  // constant_torque regularised by the I|w|/dt cap
  // pendular capillary bridges
  Real gamma_cos = 0;       // surface tension x cos(contact angle) [N/m]
  Real contact_angle = 0;   // [rad]
  Real liquid_fraction = 0; // liquid volume per particle / solid volume [-]
  Real s_min = 0;           // smallest gap used in the bridge force [m]
  bool wall = false;        // the second body is a wall (R_j -> infinity)
  bool exact_wall_bridge = false;  // exact sphere-plate bridge instead of the short form
};

inline Real shear_modulus(const Material& m) { return m.youngs / (2 * (1 + m.poisson)); }

/// Two deformable bodies.
inline InteractionSpec mix(const Material& a, const Material& b, Real mu, Real restitution) {
  InteractionSpec s;
  s.e_star = 1.0 / ((1 - a.poisson * a.poisson) / a.youngs + (1 - b.poisson * b.poisson) / b.youngs);
  s.g_star = 1.0 / ((2 - a.poisson) / shear_modulus(a) + (2 - b.poisson) / shear_modulus(b));
  s.mu = mu;
  s.restitution = restitution;
  return s;
}

/// A deformable body against an elastically rigid one.
inline InteractionSpec mix_rigid(const Material& a, Real mu, Real restitution) {
  InteractionSpec s;
  s.e_star = a.youngs / (1 - a.poisson * a.poisson);
  s.g_star = shear_modulus(a) / (2 - a.poisson);
  s.mu = mu;
  s.restitution = restitution;
  return s;
}

}  // namespace dem
