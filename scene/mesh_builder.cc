// Mesh construction helpers (mesh_builder.h).
#include "scene/mesh_builder.h"

#include <array>
#include <cmath>
#include <numbers>

#include "base/error.h"

namespace rayspace::scene::internal {
namespace {

int AddVertex(Mesh& mesh, const Eigen::Vector3d& p, const Eigen::Vector2d& uv) {
  mesh.positions.push_back(p.cast<float>());
  mesh.uvs.push_back(uv.cast<float>());
  return static_cast<int>(mesh.positions.size()) - 1;
}

double Bernstein(int i, double t) {
  const double s = 1 - t;
  switch (i) {
    case 0:
      return s * s * s;
    case 1:
      return 3 * t * s * s;
    case 2:
      return 3 * t * t * s;
    default:
      return t * t * t;
  }
}

}  // namespace

uint64_t SceneRng::Next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
double SceneRng::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
double SceneRng::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
int SceneRng::Int(int lo, int hi) {
  return lo + static_cast<int>(Next() % static_cast<uint64_t>(hi - lo + 1));
}

void AddQuad(Mesh& mesh, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
             const Eigen::Vector3d& p2, const Eigen::Vector3d& p3, const Eigen::Vector2d& uv0,
             const Eigen::Vector2d& uv1, const Eigen::Vector2d& uv2, const Eigen::Vector2d& uv3) {
  RAYSPACE_CHECK(mesh.uvs.size() == mesh.positions.size());
  const int a = AddVertex(mesh, p0, uv0), b = AddVertex(mesh, p1, uv1);
  const int c = AddVertex(mesh, p2, uv2), d = AddVertex(mesh, p3, uv3);
  mesh.triangles.emplace_back(a, b, c);
  mesh.triangles.emplace_back(a, c, d);
}

void AddBox(Mesh& walls, Mesh* roof, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const std::array<Eigen::Vector2d, 5> corners = {
      Eigen::Vector2d(lo.x(), lo.y()), Eigen::Vector2d(hi.x(), lo.y()),
      Eigen::Vector2d(hi.x(), hi.y()), Eigen::Vector2d(lo.x(), hi.y()),
      Eigen::Vector2d(lo.x(), lo.y())};
  double u = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = corners[i];
    const Eigen::Vector2d& b = corners[i + 1];
    const double length = (b - a).norm();
    // Counter-clockwise corners seen from above -> outward walls with this order.
    AddQuad(walls, {a.x(), a.y(), lo.z()}, {b.x(), b.y(), lo.z()}, {b.x(), b.y(), hi.z()},
            {a.x(), a.y(), hi.z()}, {u, lo.z()}, {u + length, lo.z()}, {u + length, hi.z()},
            {u, hi.z()});
    u += length;
  }
  Mesh& top = roof ? *roof : walls;
  AddQuad(top, {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()}, {hi.x(), hi.y(), hi.z()},
          {lo.x(), hi.y(), hi.z()}, {lo.x(), lo.y()}, {hi.x(), lo.y()}, {hi.x(), hi.y()},
          {lo.x(), hi.y()});
}

void AddParametric(Mesh& mesh, const std::function<Eigen::Vector3d(double, double)>& f, int ns,
                   int nt, double u_scale, double v_scale) {
  RAYSPACE_CHECK(ns > 0 && nt > 0 && mesh.uvs.size() == mesh.positions.size());
  const int base = static_cast<int>(mesh.positions.size());
  for (int j = 0; j <= nt; ++j) {
    for (int i = 0; i <= ns; ++i) {
      const double s = static_cast<double>(i) / ns, t = static_cast<double>(j) / nt;
      AddVertex(mesh, f(s, t), {s * u_scale, t * v_scale});
    }
  }
  auto index = [&](int i, int j) { return base + j * (ns + 1) + i; };
  for (int j = 0; j < nt; ++j) {
    for (int i = 0; i < ns; ++i) {
      mesh.triangles.emplace_back(index(i, j), index(i + 1, j), index(i + 1, j + 1));
      mesh.triangles.emplace_back(index(i, j), index(i + 1, j + 1), index(i, j + 1));
    }
  }
}

void AddEllipsoid(Mesh& mesh, const Eigen::Vector3d& center, const Eigen::Vector3d& radii,
                  int segments, int rings) {
  constexpr double kPi = std::numbers::pi;
  const double circumference = 2 * kPi * std::max(radii.x(), radii.y());
  const double meridian = kPi * radii.z();
  AddParametric(
      mesh,
      [&](double s, double t) {
        const double phi = 2 * kPi * s, theta = kPi * (t - 0.5);
        return Eigen::Vector3d(center.x() + radii.x() * std::cos(theta) * std::cos(phi),
                               center.y() + radii.y() * std::cos(theta) * std::sin(phi),
                               center.z() + radii.z() * std::sin(theta));
      },
      segments, rings, circumference, meridian);
}

void AddTube(Mesh& mesh, const std::function<Eigen::Vector3d(double)>& center,
             const std::function<double(double)>& radius, int segments, int steps) {
  constexpr double kPi = std::numbers::pi;
  // Length for metric uvs, and a rotation-minimising-enough frame: the normal
  // is the component of a fixed reference orthogonal to the tangent.
  double length = 0;
  for (int k = 0; k < 64; ++k) length += (center((k + 1) / 64.0) - center(k / 64.0)).norm();
  double max_radius = 0;
  for (int k = 0; k <= 16; ++k) max_radius = std::max(max_radius, radius(k / 16.0));
  auto frame = [&](double t, Eigen::Vector3d* n, Eigen::Vector3d* b) {
    const double h = 1e-4;
    Eigen::Vector3d tangent = center(std::min(1.0, t + h)) - center(std::max(0.0, t - h));
    tangent.normalize();
    Eigen::Vector3d ref =
        std::abs(tangent.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    *n = (ref - ref.dot(tangent) * tangent).normalized();
    *b = tangent.cross(*n);
  };
  // Parametrised as f(s = around, t = along) with normal = df/ds x df/dt outward:
  // choose the angle sense so that it is.
  AddParametric(
      mesh,
      [&](double s, double t) {
        Eigen::Vector3d n, b;
        frame(t, &n, &b);
        const double phi = -2 * kPi * s;
        return Eigen::Vector3d(center(t) + radius(t) * (std::cos(phi) * n + std::sin(phi) * b));
      },
      segments, steps, 2 * kPi * max_radius, length);
}

void AddCylinder(Mesh& side, Mesh* top, const Eigen::Vector2d& c, double radius, double z0,
                 double z1, int segments) {
  constexpr double kPi = std::numbers::pi;
  AddParametric(
      side,
      [&](double s, double t) {
        const double phi = 2 * kPi * s;
        return Eigen::Vector3d(c.x() + radius * std::cos(phi), c.y() + radius * std::sin(phi),
                               z0 + t * (z1 - z0));
      },
      segments, 1, 2 * kPi * radius, z1 - z0);
  if (!top) return;
  RAYSPACE_CHECK(top->uvs.size() == top->positions.size());
  const int center_index = AddVertex(*top, {c.x(), c.y(), z1}, c);
  const int first = static_cast<int>(top->positions.size());
  for (int i = 0; i < segments; ++i) {
    const double phi = 2 * kPi * i / segments;
    const Eigen::Vector2d p = c + radius * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    AddVertex(*top, {p.x(), p.y(), z1}, p);
  }
  for (int i = 0; i < segments; ++i) {
    top->triangles.emplace_back(center_index, first + i, first + (i + 1) % segments);
  }
}

void AddBezierPatch(Mesh& mesh, const std::array<Eigen::Vector3d, 16>& control, int n,
                    const std::function<Eigen::Vector2d(const Eigen::Vector3d&)>& uv_of_point) {
  RAYSPACE_CHECK(n > 0 && mesh.uvs.size() == mesh.positions.size());
  const int base = static_cast<int>(mesh.positions.size());
  for (int a = 0; a <= n; ++a) {
    for (int b = 0; b <= n; ++b) {
      const double s = static_cast<double>(a) / n, t = static_cast<double>(b) / n;
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) p += Bernstein(i, s) * Bernstein(j, t) * control[4 * i + j];
      }
      AddVertex(mesh, p, uv_of_point(p));
    }
  }
  auto index = [&](int a, int b) { return base + a * (n + 1) + b; };
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      mesh.triangles.emplace_back(index(a, b), index(a + 1, b), index(a + 1, b + 1));
      mesh.triangles.emplace_back(index(a, b), index(a + 1, b + 1), index(a, b + 1));
    }
  }
}

}  // namespace rayspace::scene::internal
