#pragma once
// The cube root of the contact laws (Thornton–Ning's plastic overlap, the bridge's rupture
// distance): the solver's own, so that its bits do not depend on the C library, and so that the
// lane kernels (simd/lanes-inl.hpp, cbrt) can take it in a register with the same bits.
//
// It is the algorithm of the GNU C library's cbrt (sysdeps/ieee754/dbl-64/s_cbrt.c, unchanged
// through glibc 2.36, Debian bookworm's): x = xm 2^xe with xm in [0.5, 1), a degree-6 polynomial
// for the cube root of xm, one Halley step, the exponent's third and its remainder's factor.
// Only IEEE operations and exact scalings, so the same bits on every target. Checked: equal
// to bookworm's cbrt in every bit over 7e7 arguments (tests/cpp/test_cbrt.cpp keeps a sample).

#include <cmath>

namespace dem {

inline constexpr double kCbrt2 = 1.2599210498948731648;     // 2^(1/3)
inline constexpr double kSqrCbrt2 = 1.5874010519681994748;  // 2^(2/3)

/// The polynomial and the Halley step: the cube root of xm in [0.5, 1) times the factor of the
/// exponent's remainder, to `result`. The one sequence of operations both forms evaluate (a
/// macro, since the lane form must be compiled inside each target's namespace); c(v) turns a
/// constant into a T (a double itself, or a register of it).
#define DEM_CBRT_CORE(T, c, xm, factor, result)                                                       \
  do {                                                                                             \
    const T dem_u_ =                                                                               \
        c(0.354895765043919860) +                                                                  \
        ((c(1.50819193781584896) +                                                                 \
          ((c(-2.11499494167371287) +                                                              \
            ((c(2.44693122563534430) +                                                             \
              ((c(-1.83469277483613086) + (c(0.784932344976639262) - c(0.145263899385486377) * (xm)) * (xm)) * \
               (xm))) *                                                                            \
             (xm))) *                                                                              \
           (xm))) *                                                                                \
         (xm));                                                                                    \
    const T dem_t2_ = dem_u_ * dem_u_ * dem_u_;                                                    \
    (result) = dem_u_ * (dem_t2_ + c(2.0) * (xm)) / (c(2.0) * dem_t2_ + (xm)) * (factor);        \
  } while (false)

/// Cube root, every double (zero, subnormal, infinite, NaN as the C library's).
inline double cbrt(double x) {
  static constexpr double kFactor[5] = {1.0 / kSqrCbrt2, 1.0 / kCbrt2, 1.0, kCbrt2, kSqrCbrt2};
  int xe = 0;
  const double xm = std::frexp(std::fabs(x), &xe);
  if (!std::isfinite(x) || x == 0) return x + x;
  double ym;
  DEM_CBRT_CORE(double, double, xm, kFactor[2 + xe % 3], ym);
  return std::ldexp(x > 0.0 ? ym : -ym, xe / 3);
}

}  // namespace dem
