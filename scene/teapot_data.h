// Newell's Utah teapot patch data (see teapot_data.cc).
#pragma once

#include <array>

namespace rayspace::scene {

inline constexpr int kTeapotPointCount = 306;
inline constexpr int kTeapotPatchCount = 32;
// Control points (x, y, z), z up.
extern const std::array<std::array<double, 3>, kTeapotPointCount> kTeapotPoints;
// Each patch: 4x4 control point indices (1-based), row-major (u outer, v inner).
extern const std::array<std::array<int, 16>, kTeapotPatchCount> kTeapotPatches;

}  // namespace rayspace::scene
