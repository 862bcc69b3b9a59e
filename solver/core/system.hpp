#pragma once
// Law-independent state of a run: particles, walls, loads and clock.
#include <vector>

#include "core/particles.hpp"
#include "core/team.hpp"

namespace dem {

struct Material {
  Real density = 0;   // [kg/m^3]
  Real youngs = 0;    // [Pa]
  Real poisson = 0;   // [-]
};

/// Walls move only as prescribed. Bottom punch: plane z = bottom_z under the
/// particles; top punch: plane z = top_z above them, moving at top_vz; die: inner
/// cylinder of radius die_radius about the z axis.
struct Walls {
  static constexpr int kBottom = 0, kTop = 1, kDie = 2, kCount = 3;
  bool active[kCount] = {true, true, true};
  Real bottom_z = 0;   // [m]
  Real top_z = 0;      // [m]
  Real top_vz = 0;     // [m/s], negative = moving down
  Real die_radius = 0; // [m]
};

/// Forces the particles exert on the walls, positive when compressive.
struct WallLoads {
  Real top = 0;         // axial force on the upper punch [N]
  Real bottom = 0;      // axial force on the lower punch [N]
  Real die_radial = 0;  // sum of radial (outward) forces on the die [N]
  Real die_axial = 0;   // sum of axial friction forces on the die, + downward [N]
  long n_top = 0, n_bottom = 0, n_die = 0;  // particles touching each wall
};

/// Sums that are only needed at output steps.
struct Observables {
  Real elastic_energy = 0;   // normal springs, pairs + walls [J]
  Real kinetic_energy = 0;   // with the scaled inertia that the dynamics uses [J]
  long n_contacts = 0;       // particle-particle contacts (touching)
  long n_bridges = 0;        // particle-particle liquid bridges
  long n_wall_contacts = 0;
  Real bond_energy = 0;      // intact parallel bonds [J]
  long n_bonds = 0;          // intact bonds
  long n_broken_tension = 0, n_broken_shear = 0;
};

struct System {
  Particles p;
  Material particle;
  Walls walls;
  WallLoads loads;
  Vec3 gravity = Vec3::Zero();  // [m/s^2], applied as m g with the physical mass
  Real time = 0;                // [s]
  long step = 0;
  Real mass_scaling = 1;        // inertia factor s of the current stage
  Real local_damping = 0;       // Cundall local damping factor of the current stage [-]
  Real total_volume() const {
    Real v = 0;
    for (Real r : p.r) v += 4.0 / 3.0 * kPi * r * r * r;
    return v;
  }
};

/// Sum over [0, n) in fixed blocks whose boundaries do not depend on the thread
/// count, so the rounding (and the bits) are the same with 1 or 2 threads.
template <class T, class F>
T blocked_sum(std::size_t n, F&& term) {
  constexpr std::size_t kBlocks = 64;
  T part[kBlocks];
  const std::size_t bs = (n + kBlocks - 1) / kBlocks;
  parallel_for(kBlocks, [&](std::size_t b) {
    T s{};
    const std::size_t e = std::min(n, (b + 1) * bs);
    for (std::size_t k = b * bs; k < e; ++k) s += term(k);
    part[b] = s;
  });
  T total{};
  for (std::size_t b = 0; b < kBlocks; ++b) total += part[b];
  return total;
}

}  // namespace dem
