find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB DEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(dem_tests ${DEM_TEST_SOURCES})
target_link_libraries(dem_tests PRIVATE demcore GTest::gtest_main)
target_compile_definitions(dem_tests PRIVATE DEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             DEM_BINARY="$<TARGET_FILE:dem>")
add_dependencies(dem_tests dem)
# PROCESSORS 2: many tests run the engine on two threads, and two of them side by side on
# a two-core host (ctest -j2) leave threads spinning at barriers for a partner that is not
# running: a 2 s test took over 600 s so. Each test holds both cores instead.
gtest_discover_tests(dem_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 PROCESSORS 2)
# The engine-level tests once more on the scalar path (DEM_SIMD=scalar: no lane kernel), so a
# machine whose widest target runs them above still catches a break of the scalar loops. The
# lane kernels themselves are checked against the scalar law on every target the machine has
# (Lanes.*, Kick.*).
gtest_discover_tests(dem_tests TEST_PREFIX "scalar_path."
  TEST_FILTER "Bond*:Capillary*:ChungOoi*:EnergyClosedBox*:Hard*:Rolling*:ThorntonNing*:Laws/QuarterTurn*"
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 PROCESSORS 2 ENVIRONMENT DEM_SIMD=scalar)
# The whole suite once more on CPUs without AVX-512, emulated (QEMU's user mode, Debian's
# qemu-user): a Zen 3 (AVX2 + FMA) and a Westmere (SSE4, no FMA), so the targets such a CPU has
# are the ones the lane tests find. 6-8 min each, so label "emulated" and left out of
# scripts/test.sh; `ctest --test-dir build -L emulated` runs them. The solver runs a test starts
# (DEM_BINARY) run natively: tests/python/test_emulated_cpus.py emulates whole runs.
find_program(QEMU_X86_64 qemu-x86_64)
if(QEMU_X86_64)
  foreach(model EPYC-Milan Westmere)
    add_test(NAME emulated.${model} COMMAND ${QEMU_X86_64} -cpu ${model} $<TARGET_FILE:dem_tests> --gtest_brief=1)
    set_tests_properties(emulated.${model} PROPERTIES LABELS emulated TIMEOUT 1800 PROCESSORS 2)
  endforeach()
endif()
