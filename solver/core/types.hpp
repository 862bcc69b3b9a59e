#pragma once
// SI units throughout: m, kg, s, N, Pa, J.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace dem {

using Real = double;
using Vec3 = Eigen::Vector3d;
using Index = std::int32_t;

inline constexpr Real kPi = 3.14159265358979323846;

/// A scene that cannot be run: bad key, type, range or combination. Exit code 2.
struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A run that went numerically unstable. Exit code 3.
struct InstabilityError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace dem
