find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB DEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(dem_tests ${DEM_TEST_SOURCES})
target_link_libraries(dem_tests PRIVATE demcore GTest::gtest_main)
target_compile_definitions(dem_tests PRIVATE DEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             DEM_BINARY="$<TARGET_FILE:dem>")
add_dependencies(dem_tests dem)
gtest_discover_tests(dem_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
