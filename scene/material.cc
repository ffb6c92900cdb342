// Procedural and image albedo (scene.h: Pattern, Material, EvaluateAlbedo).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "base/error.h"
#include "scene/scene.h"

namespace rayspace::scene {
namespace {

// SplitMix64 finaliser: a well-mixed 64-bit hash, fixed forever (scene content
// depends on it, so it must not change between versions or platforms).
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
uint64_t Hash(uint64_t seed, int64_t a, int64_t b) {
  return Mix(Mix(seed ^ Mix(static_cast<uint64_t>(a))) ^ static_cast<uint64_t>(b));
}

// Fractional part in [0,1) and the integer cell of x / period.
struct Cell {
  int64_t index;
  double fraction;
};
Cell Split(double x, double period) {
  const double q = x / period;
  const double f = std::floor(q);
  return {static_cast<int64_t>(f), q - f};
}

Eigen::Vector3f Checker(const Material& m, const Eigen::Vector2d& uv) {
  const Cell cu = Split(uv.x(), m.period * 0.5), cv = Split(uv.y(), m.period * 0.5);
  return ((cu.index + cv.index) & 1) ? m.accent_rgb : m.base_rgb;
}

Eigen::Vector3f Stripes(const Material& m, const Eigen::Vector2d& uv) {
  return Split(uv.x(), m.period).fraction < m.duty ? m.accent_rgb : m.base_rgb;
}

Eigen::Vector3f Grid(const Material& m, const Eigen::Vector2d& uv) {
  const bool line =
      Split(uv.x(), m.period).fraction < m.duty || Split(uv.y(), m.period).fraction < m.duty;
  return line ? m.accent_rgb : m.base_rgb;
}

// Rows of 5x7 "glyphs": each cell of size period holds one glyph drawn from 35
// hashed bits (about 45% ink), with a one-dot gap right and a two-dot gap below;
// one cell in six is a space, so rows read like words.
Eigen::Vector3f Glyphs(const Material& m, const Eigen::Vector2d& uv) {
  const Cell cu = Split(uv.x(), m.period), cv = Split(-uv.y(), m.period);  // rows top-down
  const uint64_t h = Hash(m.seed, cu.index, cv.index);
  if (h % 6 == 0) return m.base_rgb;                     // word space
  const int column = static_cast<int>(cu.fraction * 6);  // 0..4 ink, 5 gap
  const int row = static_cast<int>(cv.fraction * 9);     // 0..6 ink, 7..8 gap
  if (column >= 5 || row >= 7) return m.base_rgb;
  const uint64_t bits = Mix(h);
  const bool ink = ((bits >> (row * 5 + column)) & 1) && ((bits >> 40) % 7 != 0 || row % 2 == 0);
  return ink ? m.accent_rgb : m.base_rgb;
}

// Facade: floors of height `period` (v), bays of width `period` (u). A window is
// duty * period wide (centred in the bay) and spans 25%..80% of the floor, inside
// a dark frame 4% of the period wide; each window is dark glass (accent, with a
// mullion) or lit (warm), hashed from the seed and the bay/floor indices.
Eigen::Vector3f Windows(const Material& m, const Eigen::Vector2d& uv) {
  const Cell bay = Split(uv.x(), m.period), floor = Split(uv.y(), m.period);
  const double x = bay.fraction, y = floor.fraction;
  const double half_width = 0.5 * m.duty;  // window width = duty * period
  const double frame = 0.04;
  const double x0 = 0.5 - half_width, x1 = 0.5 + half_width, y0 = 0.25, y1 = 0.8;
  if (x < x0 - frame || x > x1 + frame || y < y0 - frame || y > y1 + frame) return m.base_rgb;
  if (x < x0 || x > x1 || y < y0 || y > y1) return 0.35f * m.base_rgb;  // frame
  const uint64_t h = Hash(m.seed, bay.index, floor.index);
  if (h % 5 == 0) return Eigen::Vector3f(0.95f, 0.85f, 0.55f);  // lit window
  // Mullion: a vertical bar in the middle of the glass.
  if (std::abs(x - 0.5) < 0.02) return 0.35f * m.base_rgb;
  const float shade = 0.8f + 0.4f * static_cast<float>((h >> 8) % 256) / 255.0f;
  return (shade * m.accent_rgb).cwiseMin(1.0f);
}

// City ground, uv = world xy in metres. Roads of width 10 m on a grid of pitch
// `period` (road centrelines at multiples of period, |coordinate| <= 2 period),
// 3 m sidewalks with 1 m tiles, dashed centre lines, zebra crossings before each
// intersection; elsewhere grass (base) with a faint 5 m plot grid.
Eigen::Vector3f CityGround(const Material& m, const Eigen::Vector2d& uv) {
  constexpr double kHalfRoad = 5.0, kSidewalk = 3.0, kExtent = 100.0;
  const Eigen::Vector3f asphalt(0.22f, 0.22f, 0.24f), paint(0.95f, 0.95f, 0.9f);
  const Eigen::Vector3f pavement(0.72f, 0.7f, 0.66f), joint(0.55f, 0.53f, 0.5f);
  const double x = uv.x(), y = uv.y();
  auto distance_to_road = [&](double c) {
    const double nearest = std::clamp(std::round(c / m.period), -2.0, 2.0) * m.period;
    return std::abs(c - nearest);
  };
  const bool inside = std::abs(x) <= kExtent && std::abs(y) <= kExtent;
  // Roads run the full extent; outside the city there is only grass.
  const double dx = inside ? distance_to_road(x) : 1e9;  // road along y (x const)
  const double dy = inside ? distance_to_road(y) : 1e9;  // road along x
  const bool on_road_y = dx < kHalfRoad, on_road_x = dy < kHalfRoad;
  if (on_road_y && on_road_x) return asphalt;  // intersection
  if (on_road_y || on_road_x) {
    const double across = on_road_y ? dx : dy;          // distance from the centreline
    const double along = on_road_y ? y : x;             // coordinate along the road
    const double cross_distance = on_road_y ? dy : dx;  // distance to the crossing road
    // Zebra crossing: 3 m band just outside the intersection, 0.5 m stripes.
    if (cross_distance > kHalfRoad + 0.5 && cross_distance < kHalfRoad + 3.5 &&
        across < kHalfRoad - 0.5) {
      return Split(across, 1.0).fraction < 0.5 ? paint : asphalt;
    }
    // Dashed centre line 0.3 m wide, 3 m dashes every 6 m.
    if (across < 0.15 && Split(along, 6.0).fraction < 0.5) return paint;
    // Solid edge lines.
    if (across > kHalfRoad - 0.45 && across < kHalfRoad - 0.3) return paint;
    return asphalt;
  }
  if (dx < kHalfRoad + kSidewalk || dy < kHalfRoad + kSidewalk) {
    const bool line = Split(x, 1.0).fraction < 0.06 || Split(y, 1.0).fraction < 0.06;
    return line ? joint : pavement;
  }
  const bool plot = Split(x, 5.0).fraction < 0.03 || Split(y, 5.0).fraction < 0.03;
  return plot ? (0.8f * m.base_rgb) : m.base_rgb;
}

Eigen::Vector3f ImageTexel(const cv::Mat& image, int x, int y) {
  x %= image.cols;
  if (x < 0) x += image.cols;
  y %= image.rows;
  if (y < 0) y += image.rows;
  const cv::Vec3f& p = image.at<cv::Vec3f>(y, x);
  return {p[0], p[1], p[2]};
}

// Bilinear, repeat. Texel (i, j) centre is at uv = ((i + 0.5) / W, 1 - (j + 0.5) / H).
Eigen::Vector3f Image(const Material& m, const Eigen::Vector2d& uv) {
  const cv::Mat& image = *m.image;
  const double px = uv.x() * image.cols - 0.5;
  const double py = (1.0 - uv.y()) * image.rows - 0.5;
  const double fx = std::floor(px), fy = std::floor(py);
  const float ax = static_cast<float>(px - fx), ay = static_cast<float>(py - fy);
  // Wrap the integer part first so huge uvs keep precision and int range.
  const int x0 = static_cast<int>(std::fmod(fx, image.cols));
  const int y0 = static_cast<int>(std::fmod(fy, image.rows));
  return (1 - ay) * ((1 - ax) * ImageTexel(image, x0, y0) + ax * ImageTexel(image, x0 + 1, y0)) +
         ay * ((1 - ax) * ImageTexel(image, x0, y0 + 1) + ax * ImageTexel(image, x0 + 1, y0 + 1));
}

}  // namespace

Eigen::Vector3f EvaluateAlbedo(const Material& material, const Eigen::Vector2d& uv) {
  if (!uv.allFinite()) return material.base_rgb;
  switch (material.pattern) {
    case Pattern::kSolid:
      return material.base_rgb;
    case Pattern::kChecker:
      return Checker(material, uv);
    case Pattern::kStripes:
      return Stripes(material, uv);
    case Pattern::kGlyphs:
      return Glyphs(material, uv);
    case Pattern::kWindows:
      return Windows(material, uv);
    case Pattern::kGrid:
      return Grid(material, uv);
    case Pattern::kCityGround:
      return CityGround(material, uv);
    case Pattern::kImage:
      RAYSPACE_CHECK(material.image && !material.image->empty() &&
                     material.image->type() == CV_32FC3);
      return Image(material, uv);
  }
  RAYSPACE_CHECK(false, "unknown pattern");
}

}  // namespace rayspace::scene
