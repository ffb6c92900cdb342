// Tiling check (Table 2 across shared edges) and layout map on hand-built meshes.
#include "mosaic/tiling_check.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>
#include <tuple>

#include "glc/adjacency.h"
#include "mosaic/io/layout_map.h"
#include "mosaic/io/tiling_report_json.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::mosaic {
namespace {

// (s,t,u,v) in the identity frame (uv plane z = 0, st plane z = 1) of the ray
// through `point` that crosses the uv plane at `uv`.
Eigen::Vector4d RayThrough(const Eigen::Vector3d& point, const Eigen::Vector2d& uv) {
  const Eigen::Vector3d d = Eigen::Vector3d(uv.x(), uv.y(), 0) - point;
  const Eigen::Vector2d st = uv + d.head<2>() / d.z();
  return {st.x(), st.y(), uv.x(), uv.y()};
}

// A ray with a fixed direction (orthographic) through `uv`.
Eigen::Vector4d RayAlong(const Eigen::Vector3d& direction, const Eigen::Vector2d& uv) {
  const Eigen::Vector2d st = uv + direction.head<2>() / direction.z();
  return {st.x(), st.y(), uv.x(), uv.y()};
}

struct MeshMaker {
  RayMesh mesh;
  MeshMaker() {
    mesh.width = 64;
    mesh.height = 64;
    mesh.frame.world_from_frame = Eigen::Isometry3d::Identity();
    mesh.frame.spacing = 1;
  }
  // A vertex at output pixel `p` whose ray passes through uv = p / 64.
  int Vertex(const Eigen::Vector2d& p, const Eigen::Vector4d& stuv, bool covered = true) {
    mesh.positions.push_back(p);
    VertexRay v;
    v.stuv = stuv;
    v.covered = covered;
    mesh.vertices.push_back(v);
    return static_cast<int>(mesh.positions.size()) - 1;
  }
  void Triangle(int a, int b, int c) { mesh.triangles.push_back({a, b, c}); }
};

const Eigen::Vector3d kCentre1(0.3, -0.2, -2.0);
const Eigen::Vector3d kCentre2(-0.4, 0.5, -3.0);
// Square corners in output pixels (away from the legend in the top-left).
const Eigen::Vector2d kP0(20, 30), kP1(60, 30), kP2(60, 62), kP3(20, 62);
Eigen::Vector2d Uv(const Eigen::Vector2d& p) { return p / 64.0; }

// The square kP0 kP1 kP2 kP3 as two triangles sharing the diagonal kP0-kP2: the
// rays of kP0, kP1 and kP2 through kCentre1, the ray of kP3 through `fourth`.
MeshMaker SquareOfTwoTriangles(const Eigen::Vector3d& fourth) {
  MeshMaker m;
  const int v0 = m.Vertex(kP0, RayThrough(kCentre1, Uv(kP0)));
  const int v1 = m.Vertex(kP1, RayThrough(kCentre1, Uv(kP1)));
  const int v2 = m.Vertex(kP2, RayThrough(kCentre1, Uv(kP2)));
  const int v3 = m.Vertex(kP3, RayThrough(fourth, Uv(kP3)));
  m.Triangle(v0, v1, v2);
  m.Triangle(v0, v2, v3);
  return m;
}

TEST(TilingTest, OnePinholeCameraHasNoViolation) {
  const MeshMaker m = SquareOfTwoTriangles(kCentre1);
  const TilingReport report = CheckTiling(m.mesh);
  ASSERT_EQ(report.types.size(), 2u);
  EXPECT_EQ(report.types[0], glc::GlcType::kPinhole);
  EXPECT_EQ(report.types[1], glc::GlcType::kPinhole);
  EXPECT_EQ(report.counts[static_cast<int>(glc::GlcType::kPinhole)], 2);
  EXPECT_EQ(report.covered_triangles, 2);
  EXPECT_EQ(report.checked_edges, 1);
  EXPECT_EQ(report.torn_edges, 0);
  EXPECT_TRUE(report.violations.empty());
}

TEST(TilingTest, PinholeNextToATransitionGlcIsAllowed) {
  const MeshMaker m = SquareOfTwoTriangles(kCentre2);  // another centre
  const TilingReport report = CheckTiling(m.mesh);
  EXPECT_EQ(report.types[0], glc::GlcType::kPinhole);
  ASSERT_TRUE(report.types[1]);
  EXPECT_NE(*report.types[1], glc::GlcType::kPinhole);
  // The shared rays intersect (at the centre), so Table 2 holds by geometry.
  EXPECT_TRUE(glc::MayShareEdge(*report.types[0], *report.types[1]));
  EXPECT_TRUE(report.violations.empty());
  EXPECT_EQ(report.checked_edges, 1);
}

TEST(TilingTest, TwoPinholesAcrossATearAreAViolation) {
  // Triangle 1 duplicates the edge's vertices at the same positions with rays
  // of another centre: the image is torn there, and two different pinholes
  // touch (Table 2: a pinhole may only touch the same pinhole).
  MeshMaker m;
  const int a0 = m.Vertex(kP0, RayThrough(kCentre1, Uv(kP0)));
  const int a1 = m.Vertex(kP1, RayThrough(kCentre1, Uv(kP1)));
  const int a2 = m.Vertex(kP2, RayThrough(kCentre1, Uv(kP2)));
  const int b0 = m.Vertex(kP0, RayThrough(kCentre2, Uv(kP0)));
  const int b2 = m.Vertex(kP2, RayThrough(kCentre2, Uv(kP2)));
  const int b3 = m.Vertex(kP3, RayThrough(kCentre2, Uv(kP3)));
  const int c = m.Vertex({5, 60}, RayThrough(kCentre1, Uv({5, 60})), /*covered=*/false);
  m.Triangle(a0, a1, a2);
  m.Triangle(b0, b2, b3);
  m.Triangle(a0, b3, c);  // uncovered
  const TilingReport report = CheckTiling(m.mesh);
  EXPECT_EQ(report.types[0], glc::GlcType::kPinhole);
  EXPECT_EQ(report.types[1], glc::GlcType::kPinhole);
  EXPECT_FALSE(report.types[2]);
  EXPECT_EQ(report.covered_triangles, 2);
  EXPECT_EQ(report.uncovered_triangles, 1);
  EXPECT_EQ(report.torn_edges, 1);
  ASSERT_EQ(report.violations.size(), 1u);
  const TilingViolation& v = report.violations[0];
  EXPECT_EQ(v.triangle_a, 0);
  EXPECT_EQ(v.triangle_b, 1);
  EXPECT_EQ(v.type_a, glc::GlcType::kPinhole);
  EXPECT_EQ(v.type_b, glc::GlcType::kPinhole);
  EXPECT_NEAR((v.pixel - 0.5 * (kP0 + kP2)).norm(), 0, 1e-12);

  const nlohmann::json json = TilingReportToJson(report);
  EXPECT_EQ(json["violation_count"], 1);
  EXPECT_EQ(json["triangles"]["per_type"]["pinhole"], 2);
  EXPECT_EQ(json["violations"][0]["types"][0], "pinhole");
}

TEST(TilingTest, PinholeNextToOrthographicAcrossATearIsAViolation) {
  MeshMaker m;
  const Eigen::Vector3d direction(0.1, -0.2, 1.0);
  const int a0 = m.Vertex(kP0, RayThrough(kCentre1, Uv(kP0)));
  const int a1 = m.Vertex(kP1, RayThrough(kCentre1, Uv(kP1)));
  const int a2 = m.Vertex(kP2, RayThrough(kCentre1, Uv(kP2)));
  const int b0 = m.Vertex(kP0, RayAlong(direction, Uv(kP0)));
  const int b2 = m.Vertex(kP2, RayAlong(direction, Uv(kP2)));
  const int b3 = m.Vertex(kP3, RayAlong(direction, Uv(kP3)));
  m.Triangle(a0, a1, a2);
  m.Triangle(b2, b3, b0);  // edge listed in the other direction
  const TilingReport report = CheckTiling(m.mesh);
  EXPECT_EQ(report.types[0], glc::GlcType::kPinhole);
  EXPECT_EQ(report.types[1], glc::GlcType::kOrthographic);
  EXPECT_FALSE(glc::MayShareEdge(glc::GlcType::kPinhole, glc::GlcType::kOrthographic));
  ASSERT_EQ(report.violations.size(), 1u);
  EXPECT_EQ(report.violations[0].type_b, glc::GlcType::kOrthographic);
}

// A ray in the plane y = y0 + slope * z (frame coordinates: uv at z = 0, st at z = 1)
// crossing the uv plane at u and the st plane at s.
Eigen::Vector4d RayInPlane(double s, double u, double y0, double slope) {
  return {s, y0 + slope, u, y0};
}

TEST(TilingTest, TwoHalvesOfOneEpiAreNoViolation) {
  // Rays of one plane, not through one point: an EPI, cut in two along the diagonal.
  MeshMaker m;
  const int v0 = m.Vertex(kP0, RayInPlane(0.0, 0.1, 0.5, 0.2));
  const int v1 = m.Vertex(kP1, RayInPlane(1.3, 0.9, 0.5, 0.2));
  const int v2 = m.Vertex(kP2, RayInPlane(0.2, 0.7, 0.5, 0.2));
  const int v3 = m.Vertex(kP3, RayInPlane(-0.6, 0.4, 0.5, 0.2));
  m.Triangle(v0, v1, v2);
  m.Triangle(v0, v2, v3);
  const TilingReport report = CheckTiling(m.mesh);
  ASSERT_EQ(report.types[0], glc::GlcType::kEpi);
  ASSERT_EQ(report.types[1], glc::GlcType::kEpi);
  EXPECT_EQ(report.checked_edges, 1);
  EXPECT_TRUE(report.violations.empty());
}

TEST(TilingTest, TwoEpisOfDifferentPlanesAcrossATearAreAViolation) {
  MeshMaker m;
  const int v0 = m.Vertex(kP0, RayInPlane(0.0, 0.1, 0.5, 0.2));
  const int v1 = m.Vertex(kP1, RayInPlane(1.3, 0.9, 0.5, 0.2));
  const int v2 = m.Vertex(kP2, RayInPlane(0.2, 0.7, 0.5, 0.2));
  // The same edge positions (kP0, kP2) with rays of another plane: a tear.
  const int w0 = m.Vertex(kP0, RayInPlane(0.0, 0.1, 0.3, -0.4));
  const int w2 = m.Vertex(kP2, RayInPlane(0.2, 0.7, 0.3, -0.4));
  const int w3 = m.Vertex(kP3, RayInPlane(-0.6, 0.4, 0.3, -0.4));
  m.Triangle(v0, v1, v2);
  m.Triangle(w0, w2, w3);
  const TilingReport report = CheckTiling(m.mesh);
  ASSERT_EQ(report.types[0], glc::GlcType::kEpi);
  ASSERT_EQ(report.types[1], glc::GlcType::kEpi);
  EXPECT_EQ(report.torn_edges, 1);
  ASSERT_EQ(report.violations.size(), 1u);
  EXPECT_EQ(report.violations[0].type_a, glc::GlcType::kEpi);
}

TEST(TilingTest, LayoutColoursFollowFigure10AndAreDistinct) {
  EXPECT_EQ(LayoutColor(glc::GlcType::kPinhole), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(LayoutColor(glc::GlcType::kXslit), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(LayoutColor(glc::GlcType::kPushbroom), cv::Vec3b(0, 200, 0));
  std::set<std::tuple<int, int, int>> colours;
  for (glc::GlcType type : glc::kAllGlcTypes) {
    const cv::Vec3b c = LayoutColor(type);
    colours.insert({c[0], c[1], c[2]});
  }
  EXPECT_EQ(colours.size(), glc::kAllGlcTypes.size());
}

TEST(TilingTest, LayoutMapFillsTrianglesWithTheirTypeColour) {
  const MeshMaker m = SquareOfTwoTriangles(kCentre2);
  const TilingReport report = CheckTiling(m.mesh);
  const cv::Mat map = DrawLayoutMap(m.mesh, report);
  ASSERT_EQ(map.type(), CV_8UC4);
  ASSERT_EQ(map.cols, 64);
  ASSERT_EQ(map.rows, 64);
  // Centroids of the two triangles.
  const Eigen::Vector2d c0 = (kP0 + kP1 + kP2) / 3, c1 = (kP0 + kP2 + kP3) / 3;
  const cv::Vec4b p0 = map.at<cv::Vec4b>(static_cast<int>(c0.y()), static_cast<int>(c0.x()));
  const cv::Vec4b p1 = map.at<cv::Vec4b>(static_cast<int>(c1.y()), static_cast<int>(c1.x()));
  EXPECT_EQ(p0, cv::Vec4b(0, 0, 255, 255));
  const cv::Vec3b expected1 = LayoutColor(*report.types[1]);
  EXPECT_EQ(p1, cv::Vec4b(expected1[0], expected1[1], expected1[2], 255));
  // Uncovered: transparent black.
  EXPECT_EQ(map.at<cv::Vec4b>(62, 3), cv::Vec4b(0, 0, 0, 0));
  // The legend (top-left) is opaque.
  EXPECT_EQ(map.at<cv::Vec4b>(1, 1)[3], 255);
}

// The overlay: a mid-grey picture faded to (128+255)/2, tinted 30 % by each
// triangle's colour inside, outlined along the shared diagonal, untouched outside.
TEST(LayoutOverlayTest, TintsTrianglesAndDrawsTheirEdgesOverTheFadedPicture) {
  const MeshMaker m = SquareOfTwoTriangles(kCentre2);
  const TilingReport report = CheckTiling(m.mesh);
  const cv::Mat picture(64, 64, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat overlay = DrawLayoutOverlay(m.mesh, report, picture);
  ASSERT_EQ(overlay.type(), CV_8UC3);
  ASSERT_EQ(overlay.size(), picture.size());
  const double faded = 0.5 * 128 + 127.5;
  const Eigen::Vector2d c0 = (kP0 + kP1 + kP2) / 3;
  const cv::Vec3b inside =
      overlay.at<cv::Vec3b>(static_cast<int>(c0.y()), static_cast<int>(c0.x()));
  const cv::Vec3b blue = LayoutColor(glc::GlcType::kPinhole);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(inside[c], 0.7 * faded + 0.3 * blue[c], 1.0) << c;
  EXPECT_EQ(overlay.at<cv::Vec3b>(62, 3), cv::Vec3b(192, 192, 192));  // uncovered: faded only
  // On the diagonal kP0-kP2 both triangles draw their outline: darker than inside.
  const Eigen::Vector2d mid = 0.5 * (kP0 + kP2);
  const cv::Vec3b edge = overlay.at<cv::Vec3b>(static_cast<int>(std::lround(mid.y())),
                                               static_cast<int>(std::lround(mid.x())));
  EXPECT_LT(edge[0] + edge[1], inside[0] + inside[1]);
  // A picture of the wrong size is a programming error.
  EXPECT_ANY_THROW(DrawLayoutOverlay(m.mesh, report, cv::Mat(10, 10, CV_8UC3)));
}

}  // namespace
}  // namespace rayspace::mosaic

namespace rayspace::mosaic {
namespace {

// Two pinhole triangles of (almost) one camera: the second's third ray misses the
// centre by 1e-11, so its type is decided with a much smaller margin.
TEST(TilingMarginTest, TheTriangleNearestABoundaryIsListedFirst) {
  const Eigen::Vector3d nudged = kCentre1 + Eigen::Vector3d(1e-11, 0, 0);
  const MeshMaker m = SquareOfTwoTriangles(nudged);
  const TilingReport report = CheckTiling(m.mesh);
  ASSERT_EQ(report.types[1], glc::GlcType::kPinhole);
  ASSERT_EQ(report.margins.size(), 2u);
  EXPECT_GT(report.margins[0], 1e5);
  EXPECT_GT(report.margins[1], 1.0);
  EXPECT_LT(report.margins[1], 1e4);
  ASSERT_EQ(report.nearest_boundary.size(), 2u);
  EXPECT_EQ(report.nearest_boundary[0].triangle, 1);
  EXPECT_EQ(report.nearest_boundary[0].decision, "waist");
  EXPECT_EQ(report.nearest_boundary[1].triangle, 0);
  const Eigen::Vector2d centroid = (kP0 + kP2 + kP3) / 3;
  EXPECT_LT((report.nearest_boundary[0].pixel - centroid).norm(), 1e-12);
  const auto& pinhole = report.min_margin[TypeIndex(glc::GlcType::kPinhole)];
  ASSERT_TRUE(pinhole.has_value());
  EXPECT_EQ(pinhole->triangle, 1);
  EXPECT_FALSE(report.min_margin[TypeIndex(glc::GlcType::kXslit)].has_value());

  const nlohmann::json json = TilingReportToJson(report);
  EXPECT_EQ(json["margins"]["min_per_type"]["pinhole"]["triangle"], 1);
  EXPECT_EQ(json["margins"]["min_per_type"]["pinhole"]["decision"], "waist");
  EXPECT_NEAR(json["margins"]["min_per_type"]["pinhole"]["margin"].get<double>(), report.margins[1],
              1e-9 * report.margins[1]);
  EXPECT_EQ(json["margins"]["nearest_boundary"].size(), 2u);
  EXPECT_FALSE(json["margins"]["min_per_type"].contains("xslit"));

  // The margin map: the nudged triangle is redder (less green) than the exact one.
  const cv::Mat map = DrawLayoutMap(m.mesh, report, LayoutMapColours::kMargin);
  const Eigen::Vector2d c0 = (kP0 + kP1 + kP2) / 3;
  const cv::Vec4b p0 = map.at<cv::Vec4b>(static_cast<int>(c0.y()), static_cast<int>(c0.x()));
  const cv::Vec4b p1 =
      map.at<cv::Vec4b>(static_cast<int>(centroid.y()), static_cast<int>(centroid.x()));
  const cv::Vec3b expected0 = MarginColor(report.margins[0]);
  const cv::Vec3b expected1 = MarginColor(report.margins[1]);
  EXPECT_EQ(p0, cv::Vec4b(expected0[0], expected0[1], expected0[2], 255));
  EXPECT_EQ(p1, cv::Vec4b(expected1[0], expected1[1], expected1[2], 255));
  EXPECT_GT(p1[0], p0[0]);  // more red
}

TEST(TilingMarginTest, MarginColoursRunFromRedToGreen) {
  EXPECT_EQ(MarginColor(1.0), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(MarginColor(0.5), cv::Vec3b(255, 0, 0));  // below 1 cannot occur; clamped
  EXPECT_EQ(MarginColor(1e3), cv::Vec3b(255, 255, 0));
  EXPECT_EQ(MarginColor(1e6), cv::Vec3b(0, 200, 0));
  EXPECT_EQ(MarginColor(std::numeric_limits<double>::infinity()), cv::Vec3b(0, 200, 0));
}

}  // namespace
}  // namespace rayspace::mosaic
