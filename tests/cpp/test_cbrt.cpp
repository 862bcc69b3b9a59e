// The solver's cube root (core/cbrt.hpp): accurate, the C library's bits where that library is
// Debian bookworm's, and the lane form (simd::cbrt_lanes, what the Thornton-Ning kernel takes)
// the scalar one's bits on every target the machine has, special values included.
#include <gnu/libc-version.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/cbrt.hpp"
#include "simd/dispatch.hpp"
#include "simd_targets.hpp"

namespace {

std::uint64_t bits_of(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// Arguments: the physical range of the plastic overlap's x^2 (1e-30..1e-12), uniformly
/// random bit patterns (every exponent, both signs) and the special values, shuffled so that
/// each kind lands in every lane.
std::vector<double> arguments(std::size_t n_random) {
  std::mt19937_64 g(7);
  std::vector<double> x;
  std::uniform_real_distribution<double> ex(-30.0, -12.0);
  for (std::size_t k = 0; k < n_random; ++k) x.push_back(std::pow(10.0, ex(g)));
  for (std::size_t k = 0; k < n_random; ++k) {
    const std::uint64_t b = g();
    double v;
    std::memcpy(&v, &b, sizeof v);
    x.push_back(v);
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (double v : {0.0, -0.0, inf, -inf, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::denorm_min(), -std::numeric_limits<double>::denorm_min(),
                   std::numeric_limits<double>::min(), std::numeric_limits<double>::max(), 1.0, 8.0, 27.0,
                   0.125, -64.0, 1e-21, 2.0, 4.0, 0.5, 0.25})
    for (int rep = 0; rep < 16; ++rep) x.push_back(v);
  std::shuffle(x.begin(), x.end(), g);
  return x;
}

}  // namespace

// glibc's cbrt is not correctly rounded (cbrt(27) is 3 less one ulp): this one has its errors.
TEST(Cbrt, SpecialValuesAndAFewUlps) {
  EXPECT_EQ(dem::cbrt(-8.0), -2.0);
  EXPECT_NEAR(dem::cbrt(27.0), 3.0, 1e-15);
  EXPECT_EQ(bits_of(dem::cbrt(0.0)), bits_of(0.0));
  EXPECT_EQ(bits_of(dem::cbrt(-0.0)), bits_of(-0.0));
  EXPECT_EQ(dem::cbrt(std::numeric_limits<double>::infinity()), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(dem::cbrt(std::numeric_limits<double>::quiet_NaN())));
  // within 3 units in the last place of the long-double root (the largest error of these
  // 4e5 arguments; a wrong coefficient or factor is off by far more)
  std::size_t worst = 0;
  for (double x : arguments(200000)) {
    if (!std::isfinite(x) || x == 0) continue;
    const double r = dem::cbrt(x);
    const double ref = double(std::cbrt(static_cast<long double>(x)));
    const std::int64_t d = std::int64_t(bits_of(r)) - std::int64_t(bits_of(ref));
    worst = std::max<std::size_t>(worst, std::size_t(d < 0 ? -d : d));
  }
  EXPECT_LE(worst, 3u) << "ulps from the long-double cube root";
}

TEST(Cbrt, SameBitsAsTheCLibraryOfDebianBookworm) {
  // glibc's cbrt is this algorithm through 2.36 (sysdeps/ieee754/dbl-64/s_cbrt.c)
  const std::string v = gnu_get_libc_version();
  if (v != "2.36") GTEST_SKIP() << "glibc " << v << ": the comparison is made against 2.36";
  std::size_t differ = 0;
  for (double x : arguments(500000))
    if (bits_of(dem::cbrt(x)) != bits_of(std::cbrt(x)) && !std::isnan(x)) ++differ;
  EXPECT_EQ(differ, 0u);
}

TEST(Cbrt, LanesSameBitsOnEveryTarget) {
  const std::vector<double> x = arguments(100000);
  std::vector<double> ref(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) ref[k] = dem::cbrt(x[k]);
  dem::test::for_each_lane_target([&] {
    // every offset, so that every tail length runs
    for (std::size_t off : {0, 1, 3, 7}) {
      std::vector<double> out(x.size() - off, -1.0);
      dem::simd::cbrt_lanes(x.data() + off, out.data(), out.size());
      std::size_t differ = 0;
      for (std::size_t k = 0; k < out.size(); ++k)
        if (bits_of(out[k]) != bits_of(ref[k + off])) ++differ;
      EXPECT_EQ(differ, 0u) << "offset " << off;
    }
  });
}
