cmake_minimum_required(VERSION 3.20)
# HDF5's CMake probe compiles C, so C must be enabled next to CXX.
project(dem LANGUAGES C CXX VERSION 0.1.0)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The default build runs on any x86-64 CPU: the lane kernels are compiled for AVX-512, AVX2 and
# SSE4 (Google Highway) and the widest the CPU has is chosen at run time (simd/dispatch.hpp).
option(DEM_NATIVE "Tune the whole build for the build machine (-march=native); it then runs on CPUs like it only" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(hwy REQUIRED)

# -ffp-contract=off: the vectorised body and the scalar tail of a loop must round
# identically, otherwise the bits depend on where a thread's chunk starts.
set(DEM_FLAGS -O3 -ffp-contract=off -fno-math-errno -Wall -Wextra -Wno-missing-field-initializers)
if(DEM_NATIVE)
  list(APPEND DEM_FLAGS -march=native)
endif()
string(REPLACE ";" " " DEM_FLAGS_STR "${DEM_FLAGS}")

# The revision is regenerated at every build, the header only rewritten when it changes.
add_custom_target(dem_revision ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/revision.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/revision.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/revision.hpp)

file(GLOB_RECURSE DEM_LIB_SOURCES CONFIGURE_DEPENDS solver/*.cpp)
list(FILTER DEM_LIB_SOURCES EXCLUDE REGEX "solver/app/")
add_library(demcore STATIC ${DEM_LIB_SOURCES})
# The targets the kernels are compiled for: AVX-512 (AVX3), AVX2, SSE4 and the baseline; SSSE3
# and AVX3_DL would add code without a kernel that uses their instructions.
set_source_files_properties(solver/simd/kernels.cpp solver/simd/paper_kernels.cpp solver/simd/bond_kernels.cpp PROPERTIES
  COMPILE_DEFINITIONS "HWY_DISABLED_TARGETS=(HWY_SSSE3|HWY_AVX3_DL)")
add_dependencies(demcore dem_revision)
target_include_directories(demcore PUBLIC solver ${CMAKE_BINARY_DIR}/generated)
target_compile_options(demcore PUBLIC ${DEM_FLAGS})
target_compile_definitions(demcore PUBLIC
  DEM_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  DEM_FLAGS="${DEM_FLAGS_STR}"
  DEM_VERSION="${PROJECT_VERSION}")
target_link_libraries(demcore PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX hdf5::hdf5 yaml-cpp fmt::fmt
  nlohmann_json::nlohmann_json OpenSSL::Crypto hwy::hwy)

add_executable(dem solver/app/main.cpp)
target_link_libraries(dem PRIVATE demcore CLI11::CLI11)

add_executable(bench_dense bench/bench_dense.cpp)
target_link_libraries(bench_dense PRIVATE demcore CLI11::CLI11)
target_compile_definitions(bench_dense PRIVATE DEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(bench_bonds bench/bench_bonds.cpp)
target_link_libraries(bench_bonds PRIVATE demcore CLI11::CLI11)
target_compile_definitions(bench_bonds PRIVATE DEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

enable_testing()
add_subdirectory(tests/cpp)
