// Random vectors whose draws come in a fixed order. In `Eigen::Vector3d(d(g), d(g), d(g))` the order
// of the three draws is unspecified (C++17 [expr.call]/8: argument evaluations are indeterminately
// sequenced; GCC evaluates them right to left, Clang left to right), so one seed gave each compiler
// other test inputs. These draw the last coordinate first: GCC's order, the one the seeds and bounds
// of the tests were chosen with.
#pragma once

#include <Eigen/Core>

namespace nir::testing {

template <class Distribution, class Generator>
Eigen::Vector2d DrawVector2(Distribution& distribution, Generator& generator) {
  const double y = distribution(generator);
  const double x = distribution(generator);
  return {x, y};
}

template <class Distribution, class Generator>
Eigen::Vector3d DrawVector3(Distribution& distribution, Generator& generator) {
  const double z = distribution(generator);
  const double y = distribution(generator);
  const double x = distribution(generator);
  return {x, y, z};
}

// Four draws, e.g. a random quaternion's (w, x, y, z).
template <class Distribution, class Generator>
Eigen::Vector4d DrawVector4(Distribution& distribution, Generator& generator) {
  Eigen::Vector4d v;
  for (int i = 3; i >= 0; --i) v[i] = distribution(generator);
  return v;
}

}  // namespace nir::testing
