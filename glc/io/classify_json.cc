#include "glc/io/classify_json.h"

#include <cmath>
#include <functional>
#include <iostream>
#include <string>

#include "base/error.h"
#include "glc/ray.h"
#include "io/atomic_file.h"
#include "io/json_io.h"

namespace rayspace::glc::io {
namespace {

namespace json_io = ::rayspace::io;
using nlohmann::json;
using nlohmann::ordered_json;

Eigen::Vector3d RequireVector3(const json& value, const std::string& where) {
  const json& array = json_io::RequireArray(value, where, 3);
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i)
    v(i) = json_io::RequireFiniteNumber(array[i], json_io::IndexName(where, i));
  return v;
}

ordered_json ToJson(const Eigen::Vector3d& v) { return ordered_json::array({v.x(), v.y(), v.z()}); }

ordered_json ToJson(const Decision& d) {
  return ordered_json{{"value", d.value}, {"tolerance", d.tolerance}, {"margin", d.Margin()}};
}

}  // namespace

Glc GlcFromJson(const json& case_object, std::string_view where) {
  const std::string prefix(where);
  const json& rays = json_io::RequireArray(json_io::RequireField(case_object, "rays", prefix),
                                           json_io::FieldName(prefix, "rays"), 3);
  const json* normal_json = json_io::OptionalField(case_object, "normal", prefix);
  const bool world = rays[0].is_object();
  Glc glc;
  if (!world) {
    if (normal_json) {
      throw InputError(json_io::FieldName(prefix, "normal") +
                       ": only allowed with {origin, direction} rays ([s,t,u,v] rays are "
                       "already in their planes' frame)");
    }
    for (int i = 0; i < 3; ++i) {
      const std::string name = json_io::IndexName(json_io::FieldName(prefix, "rays"), i);
      if (!rays[i].is_array()) {
        throw InputError(name + ": expected [s, t, u, v] like the first ray");
      }
      const json& r = json_io::RequireArray(rays[i], name, 4);
      for (int k = 0; k < 4; ++k) {
        glc.rays[i](k) = json_io::RequireFiniteNumber(r[k], json_io::IndexName(name, k));
      }
    }
    return glc;
  }
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  if (normal_json) {
    normal = RequireVector3(*normal_json, json_io::FieldName(prefix, "normal"));
    if (normal.norm() == 0.0) {
      throw InputError(json_io::FieldName(prefix, "normal") + ": must be non-zero");
    }
  }
  std::array<Ray, 3> world_rays;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const std::string name = json_io::IndexName(json_io::FieldName(prefix, "rays"), i);
    if (!rays[i].is_object()) {
      throw InputError(name + ": expected {\"origin\", \"direction\"} like the first ray");
    }
    world_rays[i].origin = RequireVector3(json_io::RequireField(rays[i], "origin", name),
                                          json_io::FieldName(name, "origin"));
    world_rays[i].direction = RequireVector3(json_io::RequireField(rays[i], "direction", name),
                                             json_io::FieldName(name, "direction"));
    if (world_rays[i].direction.norm() == 0.0) {
      throw InputError(json_io::FieldName(name, "direction") + ": must be non-zero");
    }
    centroid += world_rays[i].origin / 3.0;
  }
  // The uv plane through the origins' centroid keeps the 2PP coordinates at the
  // scale of the data; the spacing does not change the GLC.
  glc.frame = MakeTwoPlaneFrame(normal, centroid, 1.0);
  for (int i = 0; i < 3; ++i) {
    const std::string name = json_io::IndexName(json_io::FieldName(prefix, "rays"), i);
    try {
      glc.rays[i] = ToTwoPlane(glc.frame, world_rays[i]);
    } catch (const InputError& error) {
      throw InputError(name + ": " + error.what());
    }
  }
  return glc;
}

ordered_json ClassificationToJson(const Classification& c, const ClassifyJsonOptions& options) {
  ordered_json out = ordered_json::object();
  out["type"] = std::string(ToString(c.type));
  if (c.center) out["center"] = ToJson(*c.center);
  if (c.direction) out["direction"] = ToJson(*c.direction);
  if (!c.slits.empty()) {
    ordered_json slits = ordered_json::array();
    for (const Line& slit : c.slits) {
      slits.push_back(
          ordered_json{{"point", ToJson(slit.point)}, {"direction", ToJson(slit.direction)}});
    }
    out["slits"] = std::move(slits);
  }
  if (options.details) {
    ordered_json roots = ordered_json::array();
    for (int i = 0; i < c.root_count; ++i) roots.push_back(c.roots[i]);
    out["roots"] = std::move(roots);
    out["coefficients"] =
        ordered_json{{"a", c.a}, {"b", c.b}, {"c", c.c}, {"discriminant", c.discriminant}};
    ordered_json decisions = ordered_json::object();
    for (const NamedDecision& named : NamedDecisions(c)) {
      if (named.decision->tolerance > 0) {
        decisions[std::string(named.name)] = ToJson(*named.decision);
      }
    }
    out["decisions"] = std::move(decisions);
  }
  return out;
}

Classification ClassifyCase(const Glc& glc, std::string_view where) {
  const std::optional<Classification> c = TryClassify(glc);
  if (!c) {
    throw InputError(std::string(where) +
                     "generators are collinear in ray space (a 1-parameter family of "
                     "rays, not a GLC)");
  }
  return *c;
}

ordered_json MapCases(
    const json& input, std::string_view source_name,
    const std::function<ordered_json(const json&, const std::string&)>& per_case) {
  const std::string source(source_name);
  auto one = [&](const json& case_object, size_t index) {
    const std::string where = source + ": case " + std::to_string(index) + ": ";
    if (!case_object.is_object()) {
      throw InputError(source + ": case " + std::to_string(index) +
                       ": expected an object with \"rays\"");
    }
    return per_case(case_object, where);
  };
  if (input.is_object()) return one(input, 0);
  if (!input.is_array()) {
    throw InputError(source + ": expected a case object or an array of case objects");
  }
  ordered_json out = ordered_json::array();
  for (size_t i = 0; i < input.size(); ++i) out.push_back(one(input[i], i));
  return out;
}

ordered_json ClassifyJson(const json& input, std::string_view source_name,
                          const ClassifyJsonOptions& options) {
  return MapCases(input, source_name, [&](const json& case_object, const std::string& where) {
    return ClassificationToJson(ClassifyCase(GlcFromJson(case_object, where), where), options);
  });
}

std::string SourceName(const std::filesystem::path& input) {
  return input == "-" ? std::string("<stdin>") : input.string();
}

void WriteResult(const ordered_json& result, const std::optional<std::filesystem::path>& output) {
  if (output) {
    json_io::WriteTextFileAtomic(*output, result.dump(2) + "\n");
  } else {
    std::cout << result.dump(2) << "\n";
    std::cout.flush();
    if (!std::cout) throw std::runtime_error("writing to stdout failed");
  }
}

void ClassifyFile(const std::filesystem::path& input,
                  const std::optional<std::filesystem::path>& output,
                  const ClassifyJsonOptions& options) {
  // Syntax errors and numbers too large for a double (1e999) arrive as InputError.
  const json data = json_io::ReadJsonFile(input);
  WriteResult(ClassifyJson(data, SourceName(input), options), output);
}

}  // namespace rayspace::glc::io
