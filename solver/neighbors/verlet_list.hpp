#pragma once
// Cell grid + half Verlet list with a skin. A pair (i < j) is listed when
// |x_j - x_i| < R_i + R_j + skin + reach, reach being how far beyond contact
// the enabled effects act (0 without bridges). With a set of sticky pairs (the
// pairs a bridge holds), a pair beyond R_i + R_j + skin is listed only if it is
// one of them: a bridge forms only on contact, so a pair that holds none cannot act
// before the next build unless it is within the skin. The list is rebuilt only when a
// particle has moved more than half the skin since the last build; each build
// also re-sorts the particles in cell order so that neighbours sit close in memory.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"

namespace dem {

struct PairList {
  std::vector<Index> i, j;      // i < j; sorted by i, rows contiguous
  std::vector<Real> rsum;       // R_i + R_j [m]
  std::vector<Real> r_star;     // R_i R_j/(R_i + R_j) [m]
  std::vector<Real> m_star;     // m_i m_j/(m_i + m_j) of the (scaled) inertia [kg]
  // Gather order, fixed by the list and independent of the thread count:
  std::vector<Index> first_start;   // pairs with i as first: [first_start[i], first_start[i+1])
  std::vector<Index> second_start;  // entries of second_pair with i as second
  std::vector<Index> second_pair;   // pair indices, ascending within each particle
  std::size_t size() const { return i.size(); }
  template <class A>
  void state(A& a) {
    a.io(i); a.io(j); a.io(rsum); a.io(r_star); a.io(m_star);
    a.io(first_start); a.io(second_start); a.io(second_pair);
  }
};

class VerletList {
 public:
  VerletList(Real skin, Real reach) : skin_(skin), reach_(reach) {}

  Real skin() const { return skin_; }
  Real reach() const { return reach_; }
  long builds() const { return builds_; }

  /// True when some particle moved more than skin/2 since the last build.
  bool needs_rebuild(const Particles& p) const;
  /// needs_rebuild's test, for a kernel that makes it where it moves the particles: a particle
  /// has moved too far when (x - build_positions(n)[k]).squaredNorm() > rebuild_limit2().
  /// nullptr when the list was built for another particle count (needs_rebuild is true).
  const Vec3* build_positions(std::size_t n) const { return x_build_.size() == n ? x_build_.data() : nullptr; }
  Real rebuild_limit2() const { return 0.25 * skin_ * skin_; }

  /// Sort particles in cell order (returns the permutation applied, see
  /// Particles::permute) and build the list. `sticky` (sorted pair_key()s of particle
  /// ids), when given, are the only pairs listed beyond R_i + R_j + skin.
  std::vector<Index> build(Particles& p, PairList& out,
                           const std::vector<std::uint64_t>* sticky = nullptr);

  /// Per-pair inverse-mass constants after the mass scaling changed.
  static void refresh_masses(const Particles& p, PairList& out);

  /// Checkpoint state: the positions of the last build decide the next one.
  template <class A>
  void state(A& a) {
    a.io(builds_);
    a.io(x_build_);
  }

 private:
  Real skin_;
  Real reach_;
  long builds_ = 0;
  std::vector<Vec3> x_build_;
};

/// Key of the pair of particle ids a and b, either order.
inline std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

/// All pairs within the cutoff by the O(N^2) definition; for tests.
std::vector<std::pair<std::int64_t, std::int64_t>> brute_force_pairs(const Particles& p, Real skin,
                                                                     Real reach);

}  // namespace dem
