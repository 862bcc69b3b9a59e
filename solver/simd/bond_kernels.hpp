#pragma once
// The parallel bonds' lane kernel (simd/bond_kernels.cpp), compiled for the same targets as the
// other lane kernels (simd/dispatch.hpp) and run on the target they run on. Each lane performs
// exactly the IEEE operations of BondSet's scalar update in its order, so a bond gets the same
// bits in any lane of any target as in the scalar loop (tests/cpp/test_bond_lanes.cpp).
#include <cstddef>
#include <cstdint>

#include "core/types.hpp"

namespace dem::simd {

/// BondSet's per-bond arrays as the kernel reads and writes them: the state in structure-of-
/// arrays form, this step's action on each end as 3 doubles a bond (for the gather).
struct BondArrays {
  const Index* a;
  const Index* b;
  const double* r;   // bond radius R_b
  const double* kn;  // Y_b / L_0
  const double* kt;  // k_n / psi
  double* fn;
  double* mt;
  double* fs[3];
  double* mb[3];
  std::uint8_t* state;  // BreakMode
  std::uint8_t* now;    // set to 1 where a bond broke in this step
  double* sig;          // the stresses that broke it
  double* tau;
  double* f;       // force on end a
  double* ma;      // moment on end a
  double* mb_end;  // moment on end b
};

/// The update and failure check of the bonds [k0, k1) in full batches of the target's width;
/// returns where it stopped (the rest, fewer than a batch, is the caller's). `broke` is set when
/// a bond of these batches broke. A batch with a half turn of 1e-3 rad or more (std::cos and
/// std::sin instead of their series) is left alone: its intact bonds are appended to
/// deferred[n_deferred...] (at most k1 - k0 of them) for the caller's scalar update, so that the
/// kernel makes no call (a call would spill every vector register on each batch).
std::size_t bond_update(const BondArrays& b, const double* x, const double* v, const double* w,
                        std::size_t k0, std::size_t k1, double dt, double strength, bool& broke,
                        Index* deferred, std::size_t& n_deferred);

}  // namespace dem::simd
