#pragma once
// Runs a test body once on each lane target this CPU has (simd::supported() less "scalar").
#include <gtest/gtest.h>

#include "simd/dispatch.hpp"

namespace dem::test {

/// body() with each lane target forced in turn (and the kernels checked to run it), then the
/// target before (the default, or DEM_SIMD's) restored.
template <class F>
void for_each_lane_target(F body) {
  const simd::Target before = simd::active();
  for (simd::Target t : simd::supported()) {
    if (t == simd::Target::kScalar) continue;
    simd::force(t);
    SCOPED_TRACE(simd::name(t));
    const std::size_t w = t == simd::Target::kAvx512 ? 8 : (t == simd::Target::kAvx2 ? 4 : 2);
    EXPECT_EQ(simd::width(), w) << "the kernels run the forced target";
    body();
  }
  simd::force(before);
}

}  // namespace dem::test
