#include "mosaic/io/layout_json.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "base/error.h"
#include "calib/camera.h"
#include "calib/sequence.h"
#include "io/atomic_file.h"
#include "io/json_io.h"
#include "scene/scene.h"

namespace rayspace::mosaic {
namespace {

using io::FieldName;
using io::IndexName;
using nlohmann::json;

Eigen::Vector2d ReadVec2(const json& value, const std::string& where) {
  io::RequireArray(value, where, 2);
  return {io::RequireFiniteNumber(value[0], IndexName(where, 0)),
          io::RequireFiniteNumber(value[1], IndexName(where, 1))};
}

Eigen::Vector3d ReadVec3(const json& value, const std::string& where) {
  io::RequireArray(value, where, 3);
  return {io::RequireFiniteNumber(value[0], IndexName(where, 0)),
          io::RequireFiniteNumber(value[1], IndexName(where, 1)),
          io::RequireFiniteNumber(value[2], IndexName(where, 2))};
}

void RequireKnownKeys(const json& object, const std::set<std::string>& keys,
                      const std::string& where) {
  for (const auto& [key, value] : object.items()) {
    if (!keys.count(key)) throw InputError(FieldName(where, key) + ": unknown field");
  }
}

Eigen::Affine2d ReadPlacement(const json& value, const std::string& where) {
  if (!value.is_object()) throw InputError(where + ": expected an object");
  if (const json* matrix = io::OptionalField(value, "matrix", where)) {
    RequireKnownKeys(value, {"matrix"}, where);
    const std::string w = FieldName(where, "matrix");
    io::RequireArray(*matrix, w, 2);
    Eigen::Affine2d placement = Eigen::Affine2d::Identity();
    for (int r = 0; r < 2; ++r) {
      const std::string row = IndexName(w, r);
      io::RequireArray((*matrix)[r], row, 3);
      for (int c = 0; c < 3; ++c) {
        placement.matrix()(r, c) = io::RequireFiniteNumber((*matrix)[r][c], IndexName(row, c));
      }
    }
    return placement;
  }
  RequireKnownKeys(value, {"translate", "rotate_deg", "scale"}, where);
  Eigen::Vector2d translate = Eigen::Vector2d::Zero();
  double rotate_deg = 0;
  Eigen::Vector2d scale = Eigen::Vector2d::Ones();
  if (const json* t = io::OptionalField(value, "translate", where)) {
    translate = ReadVec2(*t, FieldName(where, "translate"));
  }
  if (const json* r = io::OptionalField(value, "rotate_deg", where)) {
    rotate_deg = io::RequireFiniteNumber(*r, FieldName(where, "rotate_deg"));
  }
  if (const json* s = io::OptionalField(value, "scale", where)) {
    const std::string w = FieldName(where, "scale");
    if (s->is_array()) {
      scale = ReadVec2(*s, w);
    } else {
      scale.setConstant(io::RequireFiniteNumber(*s, w));
    }
  }
  return MakePlacement(translate, rotate_deg, scale);
}

std::array<int, 2> ReadSize(const json& value, const std::string& where) {
  io::RequireArray(value, where, 2);
  return {io::RequireInt(value[0], IndexName(where, 0)),
          io::RequireInt(value[1], IndexName(where, 1))};
}

FragmentSpec ReadFragment(const json& value, size_t index, const std::string& where) {
  if (!value.is_object()) throw InputError(where + ": expected an object");
  RequireKnownKeys(value, {"name", "source", "crop", "placement"}, where);
  FragmentSpec spec;
  spec.name = "fragment" + std::to_string(index);
  if (const json* name = io::OptionalField(value, "name", where)) {
    spec.name = io::RequireString(*name, FieldName(where, "name"));
  }
  const std::string source_where = FieldName(where, "source");
  const json& source = io::RequireField(value, "source", where);
  if (!source.is_object() || source.size() != 1) {
    throw InputError(source_where +
                     ": expected an object with exactly one of view, pushbroom, xslit, glc, "
                     "camera");
  }
  const std::string kind = source.begin().key();
  const json& body = source.begin().value();
  const std::string body_where = FieldName(source_where, kind);
  if (kind == "view") {
    spec.kind = FragmentKind::kView;
    spec.view = io::RequireString(body, body_where);
  } else if (kind == "pushbroom" || kind == "xslit") {
    spec.kind = kind == "pushbroom" ? FragmentKind::kPushbroom : FragmentKind::kXslit;
    std::set<std::string> keys = {"from_view", "to_view", "size", "focal_px"};
    if (spec.kind == FragmentKind::kXslit) keys.insert("second_slit_distance");
    if (!body.is_object()) throw InputError(body_where + ": expected an object");
    RequireKnownKeys(body, keys, body_where);
    spec.from_view = io::RequireString(io::RequireField(body, "from_view", body_where),
                                       FieldName(body_where, "from_view"));
    spec.to_view = io::RequireString(io::RequireField(body, "to_view", body_where),
                                     FieldName(body_where, "to_view"));
    const auto size =
        ReadSize(io::RequireField(body, "size", body_where), FieldName(body_where, "size"));
    spec.width = size[0];
    spec.height = size[1];
    if (const json* f = io::OptionalField(body, "focal_px", body_where)) {
      spec.focal_px = io::RequireFiniteNumber(*f, FieldName(body_where, "focal_px"));
    }
    if (spec.kind == FragmentKind::kXslit) {
      spec.second_slit_distance =
          io::RequireFiniteNumber(io::RequireField(body, "second_slit_distance", body_where),
                                  FieldName(body_where, "second_slit_distance"));
    }
  } else if (kind == "glc") {
    spec.kind = FragmentKind::kGlc;
    if (!body.is_object()) throw InputError(body_where + ": expected an object");
    RequireKnownKeys(body, {"size", "generators"}, body_where);
    const auto size =
        ReadSize(io::RequireField(body, "size", body_where), FieldName(body_where, "size"));
    spec.width = size[0];
    spec.height = size[1];
    const std::string gw = FieldName(body_where, "generators");
    const json& generators =
        io::RequireArray(io::RequireField(body, "generators", body_where), gw, 3);
    for (size_t i = 0; i < 3; ++i) {
      const std::string w = IndexName(gw, i);
      const json& g = generators[i];
      if (!g.is_object()) throw InputError(w + ": expected an object");
      RequireKnownKeys(g, {"pixel", "origin", "direction"}, w);
      spec.generators[i].pixel = ReadVec2(io::RequireField(g, "pixel", w), FieldName(w, "pixel"));
      spec.generators[i].origin =
          ReadVec3(io::RequireField(g, "origin", w), FieldName(w, "origin"));
      spec.generators[i].direction =
          ReadVec3(io::RequireField(g, "direction", w), FieldName(w, "direction"));
    }
  } else if (kind == "camera") {
    spec.kind = FragmentKind::kCamera;
    if (!body.is_object()) throw InputError(body_where + ": expected an object");
    RequireKnownKeys(body, {"width", "height", "intrinsics", "world_from_cam", "look_at"},
                     body_where);
    json camera = body;
    if (const json* look_at = io::OptionalField(body, "look_at", body_where)) {
      // A pose from a centre, a point looked at and the world's up (calib::LookAt).
      const std::string w = FieldName(body_where, "look_at");
      if (body.contains("world_from_cam")) {
        throw InputError(w + ": give \"world_from_cam\" or \"look_at\", not both");
      }
      if (!look_at->is_object()) throw InputError(w + ": expected an object");
      RequireKnownKeys(*look_at, {"center", "target", "up"}, w);
      const Eigen::Vector3d center =
          ReadVec3(io::RequireField(*look_at, "center", w), FieldName(w, "center"));
      const Eigen::Vector3d target =
          ReadVec3(io::RequireField(*look_at, "target", w), FieldName(w, "target"));
      Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
      if (const json* u = io::OptionalField(*look_at, "up", w))
        up = ReadVec3(*u, FieldName(w, "up"));
      if (!((target - center).norm() > 0)) throw InputError(w + ": target equals center");
      Eigen::Isometry3d pose;
      try {
        pose = calib::LookAt(center, target - center, up);
      } catch (const InputError& error) {
        throw InputError(w + ": " + error.what());
      }
      camera.erase("look_at");
      camera["world_from_cam"] =
          calib::CameraToJson(calib::Camera{1, 1, {}, pose})["world_from_cam"];
    }
    spec.camera = calib::CameraFromJson(camera, body_where);
    spec.width = spec.camera.width;
    spec.height = spec.camera.height;
  } else {
    throw InputError(source_where + ": unknown fragment source \"" + kind +
                     "\" (expected view, pushbroom, xslit, glc or camera)");
  }
  if (const json* crop = io::OptionalField(value, "crop", where)) {
    const std::string w = FieldName(where, "crop");
    io::RequireArray(*crop, w);
    for (size_t i = 0; i < crop->size(); ++i) {
      spec.crop.push_back(ReadVec2((*crop)[i], IndexName(w, i)));
    }
    if (spec.crop.size() < 3) {
      throw InputError(w + ": a crop polygon needs at least 3 points, got " +
                       std::to_string(spec.crop.size()));
    }
  }
  if (const json* placement = io::OptionalField(value, "placement", where)) {
    spec.output_from_fragment = ReadPlacement(*placement, FieldName(where, "placement"));
  }
  return spec;
}

json Vec(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }
json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Layout LayoutFromJson(const json& value, const std::filesystem::path& base_dir,
                      std::string_view where_view) {
  const std::string where(where_view);
  const std::string top = where + ": ";
  if (!value.is_object()) throw InputError(where + ": expected a JSON object");
  RequireKnownKeys(value,
                   {"version", "sequence", "output", "mesh", "frame", "frames", "radiance",
                    "uncovered", "supersampling", "sampling_planes", "fragments", "comment"},
                   top);
  const int version = io::RequireInt(io::RequireField(value, "version", top), top + "version");
  if (version != kLayoutVersion) {
    throw InputError(top + "version: unsupported layout version " + std::to_string(version) +
                     " (expected " + std::to_string(kLayoutVersion) + ")");
  }
  Layout layout;
  layout.where = where;
  // The radiance source: a 3D model (radiance.model / radiance.builtin) or a sequence.
  const json* radiance = io::OptionalField(value, "radiance", top);
  const json* model = radiance ? io::OptionalField(*radiance, "model", top + "radiance") : nullptr;
  const json* builtin =
      radiance ? io::OptionalField(*radiance, "builtin", top + "radiance") : nullptr;
  if (model || builtin) {
    const std::string w = top + "radiance";
    if (model && builtin) {
      throw InputError(w + ": give \"model\" (an OBJ file) or \"builtin\", not both");
    }
    if (value.contains("sequence")) {
      throw InputError(top + "sequence: a layout renders a sequence or the 3D model of " +
                       std::string(model ? "radiance.model" : "radiance.builtin") + ", not both");
    }
    for (const char* key : {"proxy", "views", "plane", "plane_z", "interpolation", "minification",
                            "consensus_views"}) {
      if (radiance->contains(key)) {
        throw InputError(w + "." + key +
                         ": for a sequence's light field; a 3D model is ray traced");
      }
    }
    RadianceSpec::Model spec;
    if (model) {
      const std::filesystem::path obj = io::RequireString(*model, w + ".model");
      if (obj.empty()) throw InputError(w + ".model: empty path");
      spec.obj = obj.is_absolute() ? obj : (base_dir / obj).lexically_normal();
      if (radiance->contains("seed")) {
        throw InputError(w + ".seed: for a built-in scene, not an OBJ model");
      }
      std::error_code error;
      if (!std::filesystem::is_regular_file(spec.obj, error)) {
        throw InputError(w + ".model: no such file " + spec.obj.string());
      }
    } else {
      spec.builtin = io::RequireString(*builtin, w + ".builtin");
      const std::vector<std::string> names = scene::BuiltinSceneNames();
      if (std::find(names.begin(), names.end(), spec.builtin) == names.end()) {
        std::string known;
        for (const auto& name : names) known += (known.empty() ? "" : ", ") + name;
        throw InputError(w + ".builtin: unknown built-in scene \"" + spec.builtin +
                         "\" (expected " + known + ")");
      }
      if (const json* seed = io::OptionalField(*radiance, "seed", w)) {
        if (!seed->is_number_unsigned()) {
          throw InputError(w + ".seed: expected an unsigned integer");
        }
        spec.seed = seed->get<uint64_t>();
      }
    }
    layout.radiance.model = spec;
  } else {
    if (radiance && radiance->contains("seed")) {
      throw InputError(top + "radiance.seed: for a built-in scene (radiance.builtin)");
    }
    if (!value.contains("sequence")) {
      throw InputError(top +
                       "sequence: missing (or give a 3D model as radiance.model or "
                       "radiance.builtin)");
    }
    const std::filesystem::path sequence =
        io::RequireString(io::RequireField(value, "sequence", top), top + "sequence");
    if (sequence.empty()) throw InputError(top + "sequence: empty path");
    layout.sequence = sequence.is_absolute() ? sequence : (base_dir / sequence).lexically_normal();
  }

  const json& output = io::RequireField(value, "output", top);
  RequireKnownKeys(output, {"width", "height"}, top + "output");
  layout.width =
      io::RequireInt(io::RequireField(output, "width", top + "output"), top + "output.width");
  layout.height =
      io::RequireInt(io::RequireField(output, "height", top + "output"), top + "output.height");
  if (const json* mesh = io::OptionalField(value, "mesh", top)) {
    RequireKnownKeys(*mesh, {"cell_px", "min_px", "max_px", "tolerance_px"}, top + "mesh");
    const json* cell = io::OptionalField(*mesh, "cell_px", top + "mesh");
    if (cell != nullptr && cell->is_string()) {
      if (cell->get<std::string>() != "auto") {
        throw InputError(top + "mesh.cell_px: expected a cell size in pixels or \"auto\", got \"" +
                         cell->get<std::string>() + "\"");
      }
      AdaptiveCellSpec& spec = layout.adaptive_cells.emplace();
      if (const json* v = io::OptionalField(*mesh, "min_px", top + "mesh")) {
        spec.min_px = io::RequireInt(*v, top + "mesh.min_px");
      }
      if (const json* v = io::OptionalField(*mesh, "max_px", top + "mesh")) {
        spec.max_px = io::RequireInt(*v, top + "mesh.max_px");
      }
      if (const json* v = io::OptionalField(*mesh, "tolerance_px", top + "mesh")) {
        spec.tolerance_px = io::RequireFiniteNumber(*v, top + "mesh.tolerance_px");
      }
    } else {
      if (cell != nullptr) layout.cell_px = io::RequireInt(*cell, top + "mesh.cell_px");
      for (const char* key : {"min_px", "max_px", "tolerance_px"}) {
        if (mesh->contains(key)) {
          throw InputError(top + "mesh." + key + ": only with \"cell_px\": \"auto\"");
        }
      }
    }
  }
  auto read_frame = [](const json& frame, const std::string& w) {
    FrameSpec spec;
    spec.origin = ReadVec3(io::RequireField(frame, "origin", w), w + ".origin");
    spec.normal = ReadVec3(io::RequireField(frame, "normal", w), w + ".normal");
    spec.spacing = io::RequireFiniteNumber(io::RequireField(frame, "spacing", w), w + ".spacing");
    return spec;
  };
  if (const json* frame = io::OptionalField(value, "frame", top)) {
    const std::string w = top + "frame";
    RequireKnownKeys(*frame, {"origin", "normal", "spacing"}, w);
    layout.frame = read_frame(*frame, w);
  }
  if (const json* frames = io::OptionalField(value, "frames", top)) {
    if (!frames->is_array() || frames->empty()) {
      throw InputError(top + "frames: expected a non-empty array of frames");
    }
    for (size_t i = 0; i < frames->size(); ++i) {
      const std::string w = top + "frames[" + std::to_string(i) + "]";
      const json& frame = (*frames)[i];
      RequireKnownKeys(frame, {"x", "origin", "normal", "spacing"}, w);
      const json& x = io::RequireField(frame, "x", w);
      if (!x.is_array() || x.size() != 2) {
        throw InputError(w + ".x: expected [x_begin, x_end] in output pixels");
      }
      ColumnFrameSpec spec;
      spec.x_begin = io::RequireFiniteNumber(x[0], w + ".x[0]");
      spec.x_end = io::RequireFiniteNumber(x[1], w + ".x[1]");
      spec.frame = read_frame(frame, w);
      layout.frames.push_back(spec);
    }
  }
  if (radiance) {
    const std::string w = top + "radiance";
    RequireKnownKeys(*radiance,
                     {"proxy", "plane", "plane_z", "views", "interpolation", "minification",
                      "consensus_views", "model", "builtin", "seed"},
                     w);
    // An enum named by a string field: `parse` gives it, or none for an unknown name.
    auto read_enum = [&](const char* key, std::string_view what, auto parse, std::string_view names,
                         auto* value) {
      const json* field = io::OptionalField(*radiance, key, w);
      if (field == nullptr) return;
      const std::string name = io::RequireString(*field, w + "." + key);
      const auto parsed = parse(name);
      if (!parsed) {
        throw InputError(w + "." + key + ": unknown " + std::string(what) + " \"" + name +
                         "\" (expected " + std::string(names) + ")");
      }
      *value = *parsed;
    };
    read_enum(
        "proxy", "proxy",
        [](const std::string& name) -> std::optional<ProxyChoice> {
          for (ProxyChoice choice :
               {ProxyChoice::kAuto, ProxyChoice::kDepthMaps, ProxyChoice::kPlane}) {
            if (name == ToString(choice)) return choice;
          }
          return std::nullopt;
        },
        "auto, depth_maps or plane", &layout.radiance.proxy);
    const json* plane = io::OptionalField(*radiance, "plane", w);
    const json* z = io::OptionalField(*radiance, "plane_z", w);
    if (plane && z) throw InputError(w + ": give \"plane\" or its shorthand \"plane_z\", not both");
    if (z) layout.radiance.plane = glc::PlaneAtZ(io::RequireFiniteNumber(*z, w + ".plane_z"));
    if (plane && !(plane->is_string() && plane->get<std::string>() == "auto")) {
      const std::string pw = w + ".plane";
      if (!plane->is_object()) {
        throw InputError(pw +
                         ": expected {\"point\": [x, y, z], \"normal\": [x, y, z]} or \"auto\"");
      }
      RequireKnownKeys(*plane, {"point", "normal"}, pw);
      glc::Plane spec;
      spec.point = ReadVec3(io::RequireField(*plane, "point", pw), pw + ".point");
      spec.normal = ReadVec3(io::RequireField(*plane, "normal", pw), pw + ".normal");
      if (!(spec.normal.norm() > 1e-12)) throw InputError(pw + ".normal: zero vector");
      spec.normal.normalize();
      layout.radiance.plane = spec;
    }
    if (const json* k = io::OptionalField(*radiance, "views", w)) {
      if (k->is_string() && k->get<std::string>() == "auto") {
        layout.radiance.views_auto = true;
      } else if (k->is_string()) {
        throw InputError(w + ".views: expected a number of views or \"auto\", got \"" +
                         k->get<std::string>() + "\"");
      } else {
        layout.radiance.views = io::RequireInt(*k, w + ".views");
      }
    }
    read_enum("interpolation", "kernel", scene::ParseInterpolation, scene::kInterpolationNames,
              &layout.radiance.interpolation);
    read_enum("minification", "minification", scene::ParseMinification, scene::kMinificationNames,
              &layout.radiance.minification);
    if (const json* n = io::OptionalField(*radiance, "consensus_views", w)) {
      const int views = io::RequireInt(*n, w + ".consensus_views");
      if (views < 0 || views > RadianceSpec::kMaxConsensusViews) {
        throw InputError(w + ".consensus_views: expected 0 (the nearest hit) to " +
                         std::to_string(RadianceSpec::kMaxConsensusViews) + " views, got " +
                         std::to_string(views));
      }
      layout.radiance.consensus_views = views;
    }
  }
  if (const json* uncovered = io::OptionalField(value, "uncovered", top)) {
    if (uncovered->is_string()) {
      if (uncovered->get<std::string>() != "transparent") {
        throw InputError(top + "uncovered: expected \"transparent\" or [r, g, b]");
      }
    } else {
      const Eigen::Vector3d rgb = ReadVec3(*uncovered, top + "uncovered");
      layout.uncovered_transparent = false;
      layout.uncovered_rgb = rgb.cast<float>();
    }
  }
  if (const json* ss = io::OptionalField(value, "supersampling", top)) {
    layout.supersampling = io::RequireInt(*ss, top + "supersampling");
  }
  if (const json* planes = io::OptionalField(value, "sampling_planes", top)) {
    if (!planes->is_boolean()) {
      throw InputError(top + "sampling_planes: expected true or false, got " + planes->dump());
    }
    layout.sampling_planes = planes->get<bool>();
  }
  const json& fragments =
      io::RequireArray(io::RequireField(value, "fragments", top), top + "fragments");
  for (size_t i = 0; i < fragments.size(); ++i) {
    layout.fragments.push_back(ReadFragment(fragments[i], i, IndexName(top + "fragments", i)));
  }
  ValidateLayout(layout);
  return layout;
}

Layout LoadLayout(const std::filesystem::path& file) {
  json value;
  try {
    value = io::ReadJsonFile(file);
  } catch (const json::exception& error) {
    // e.g. a number that overflows a double ("1e999"): still the user's file.
    throw InputError(file.string() + ": " + error.what());
  }
  return LayoutFromJson(value, std::filesystem::absolute(file).parent_path(), file.string());
}

json LayoutToJson(const Layout& layout, const std::filesystem::path& base_dir) {
  json out;
  out["version"] = kLayoutVersion;
  // Paths relative to `base_dir` where they lie below it.
  auto relative = [&](std::filesystem::path path) {
    if (!base_dir.empty() && path.is_absolute()) {
      const std::filesystem::path below =
          path.lexically_relative(std::filesystem::absolute(base_dir));
      if (!below.empty()) path = below;
    }
    return path.generic_string();
  };
  if (!layout.radiance.model) out["sequence"] = relative(layout.sequence);
  out["output"] = {{"width", layout.width}, {"height", layout.height}};
  out["mesh"] = MeshToJson(layout);
  if (layout.frame) {
    out["frame"] = {{"origin", Vec(layout.frame->origin)},
                    {"normal", Vec(layout.frame->normal)},
                    {"spacing", layout.frame->spacing}};
  }
  for (const ColumnFrameSpec& spec : layout.frames) {
    out["frames"].push_back({{"x", {spec.x_begin, spec.x_end}},
                             {"origin", Vec(spec.frame.origin)},
                             {"normal", Vec(spec.frame.normal)},
                             {"spacing", spec.frame.spacing}});
  }
  if (const auto& model = layout.radiance.model) {
    out["radiance"] = model->obj.empty() ? json{{"builtin", model->builtin}, {"seed", model->seed}}
                                         : json{{"model", relative(model->obj)}};
  } else {
    out["radiance"] = {
        {"proxy", std::string(ToString(layout.radiance.proxy))},
        {"views", layout.radiance.views_auto ? json("auto") : json(layout.radiance.views)}};
    // Written only when not the default, so that existing layouts read and write back
    // unchanged.
    if (layout.radiance.interpolation != scene::Interpolation::kBilinear) {
      out["radiance"]["interpolation"] = std::string(ToString(layout.radiance.interpolation));
    }
    if (layout.radiance.minification != scene::Minification::kMip) {
      out["radiance"]["minification"] = std::string(ToString(layout.radiance.minification));
    }
    if (layout.radiance.consensus_views != RadianceSpec{}.consensus_views) {
      out["radiance"]["consensus_views"] = layout.radiance.consensus_views;
    }
  }
  if (const auto& plane = layout.radiance.plane) {
    out["radiance"]["plane"] = {{"point", Vec(plane->point)}, {"normal", Vec(plane->normal)}};
  } else if (!layout.radiance.model) {
    out["radiance"]["plane"] = "auto";
  }
  if (layout.uncovered_transparent) {
    out["uncovered"] = "transparent";
  } else {
    out["uncovered"] =
        json::array({layout.uncovered_rgb.x(), layout.uncovered_rgb.y(), layout.uncovered_rgb.z()});
  }
  out["supersampling"] = layout.supersampling;
  // Written only when on, so that existing layouts read and write back unchanged.
  if (layout.sampling_planes) out["sampling_planes"] = true;
  json fragments = json::array();
  for (const FragmentSpec& f : layout.fragments) {
    json fragment;
    fragment["name"] = f.name;
    json source;
    switch (f.kind) {
      case FragmentKind::kView:
        source["view"] = f.view;
        break;
      case FragmentKind::kPushbroom:
      case FragmentKind::kXslit: {
        json body = {{"from_view", f.from_view},
                     {"to_view", f.to_view},
                     {"size", json::array({f.width, f.height})}};
        if (f.focal_px > 0) body["focal_px"] = f.focal_px;
        if (f.kind == FragmentKind::kXslit) body["second_slit_distance"] = f.second_slit_distance;
        source[std::string(ToString(f.kind))] = body;
        break;
      }
      case FragmentKind::kGlc: {
        json generators = json::array();
        for (const auto& g : f.generators) {
          generators.push_back({{"pixel", Vec(g.pixel)},
                                {"origin", Vec(g.origin)},
                                {"direction", Vec(g.direction)}});
        }
        source["glc"] = {{"size", json::array({f.width, f.height})}, {"generators", generators}};
        break;
      }
      case FragmentKind::kCamera:
        source["camera"] = calib::CameraToJson(f.camera);
        break;
    }
    fragment["source"] = source;
    if (!f.crop.empty()) {
      json crop = json::array();
      for (const auto& p : f.crop) crop.push_back(Vec(p));
      fragment["crop"] = crop;
    }
    const auto& m = f.output_from_fragment.matrix();
    fragment["placement"] = {{"matrix", json::array({json::array({m(0, 0), m(0, 1), m(0, 2)}),
                                                     json::array({m(1, 0), m(1, 1), m(1, 2)})})}};
    fragments.push_back(fragment);
  }
  out["fragments"] = fragments;
  return out;
}

void SaveLayout(const Layout& layout, const std::filesystem::path& file) {
  ValidateLayout(layout);
  io::WriteJsonFileAtomic(file,
                          LayoutToJson(layout, std::filesystem::absolute(file).parent_path()));
}

json MeshToJson(const Layout& layout) {
  if (const auto& adaptive = layout.adaptive_cells) {
    return {{"cell_px", "auto"},
            {"min_px", adaptive->min_px},
            {"max_px", adaptive->max_px},
            {"tolerance_px", adaptive->tolerance_px}};
  }
  return {{"cell_px", layout.cell_px}};
}

}  // namespace rayspace::mosaic
