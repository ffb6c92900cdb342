#include "glc/io/project_json.h"

#include <string>
#include <vector>

#include "base/error.h"
#include "glc/io/classify_json.h"
#include "io/json_io.h"

namespace rayspace::glc::io {
namespace {

namespace json_io = ::rayspace::io;
using nlohmann::json;
using nlohmann::ordered_json;

ordered_json ToJson(const Eigen::Vector3d& v) { return ordered_json::array({v.x(), v.y(), v.z()}); }

std::string_view SetName(SingularSet set) {
  switch (set) {
    case SingularSet::kCenter:
      return "center";
    case SingularSet::kSlit:
      return "slit";
    case SingularSet::kEpiPlane:
      return "epi_plane";
    case SingularSet::kNone:
      break;
  }
  return "none";
}

}  // namespace

ordered_json PointProjectionToJson(const Glc& glc, const Eigen::Vector3d& point,
                                   const PointProjection& projection, bool two_plane) {
  ordered_json out{{"point", ToJson(point)}};
  switch (projection.status) {
    case PointStatus::kUnique: {
      const Projection& p = projection.projection;
      out["status"] = "unique";
      out["a"] = p.a;
      out["b"] = p.b;
      out["ray"] =
          ordered_json{{"origin", ToJson(p.ray.origin)}, {"direction", ToJson(p.ray.direction)}};
      if (two_plane) {
        const Eigen::Vector4d stuv = RayAt(glc, p.a, p.b);
        out["stuv"] = ordered_json::array({stuv(0), stuv(1), stuv(2), stuv(3)});
      }
      break;
    }
    case PointStatus::kSingular:
      out["status"] = "singular";
      out["on"] = std::string(SetName(projection.singular));
      if (projection.singular == SingularSet::kSlit) out["slit"] = projection.slit;
      break;
    case PointStatus::kNoRay:
      out["status"] = "no_ray";
      break;
  }
  return out;
}

ordered_json ProjectJson(const json& input, std::string_view source_name) {
  return MapCases(input, source_name, [](const json& case_object, const std::string& where) {
    // Points first: their errors do not depend on the GLC.
    const std::string field = json_io::FieldName(where, "points");
    const json& points_json =
        json_io::RequireArray(json_io::RequireField(case_object, "points", where), field);
    std::vector<Eigen::Vector3d> points;
    points.reserve(points_json.size());
    for (size_t i = 0; i < points_json.size(); ++i) {
      const std::string name = json_io::IndexName(field, i);
      const json& p = json_io::RequireArray(points_json[i], name, 3);
      Eigen::Vector3d point;
      for (int k = 0; k < 3; ++k) {
        point(k) = json_io::RequireFiniteNumber(p[k], json_io::IndexName(name, k));
      }
      points.push_back(point);
    }
    const Glc glc = GlcFromJson(case_object, where);
    const Classification classification = ClassifyCase(glc, where);
    const bool two_plane = !case_object.at("rays")[0].is_object();
    ordered_json projections = ordered_json::array();
    for (const Eigen::Vector3d& point : points) {
      projections.push_back(
          PointProjectionToJson(glc, point, ProjectPoint(glc, classification, point), two_plane));
    }
    return ordered_json{{"type", std::string(ToString(classification.type))},
                        {"projections", std::move(projections)}};
  });
}

void ProjectFile(const std::filesystem::path& input,
                 const std::optional<std::filesystem::path>& output) {
  const json data = json_io::ReadJsonFile(input);
  WriteResult(ProjectJson(data, SourceName(input)), output);
}

}  // namespace rayspace::glc::io
