// Wavefront OBJ + MTL scenes through tinyobjloader (scene.h: LoadObjScene).
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "io/image_io.h"
#include "io/text_file.h"
#include "scene/scene.h"

namespace rayspace::scene {
namespace {

// An image texture as CV_32FC3 RGB in [0,1] (grey is replicated, alpha dropped).
std::shared_ptr<const cv::Mat> ReadTexture(const std::filesystem::path& obj_file,
                                           const std::string& material_name,
                                           const std::filesystem::path& texture) {
  const std::string where = obj_file.string() + ": material '" + material_name + "': map_Kd";
  if (!std::filesystem::is_regular_file(texture)) {
    throw InputError(where + ": no such texture file '" + texture.string() + "'");
  }
  cv::Mat image;
  try {
    image = io::ReadImage(texture, io::PixelType::kFloat);
  } catch (const InputError& error) {
    throw InputError(where + ": " + error.what());
  }
  cv::Mat rgb;
  switch (image.channels()) {
    case 1:
      cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      rgb = image;
      break;
    case 4:
      cv::cvtColor(image, rgb, cv::COLOR_RGBA2RGB);
      break;
    default:
      throw InputError(where + ": expected a 1, 3 or 4 channel image, '" + texture.string() +
                       "' has " + std::to_string(image.channels()));
  }
  if (rgb.empty()) throw InputError(where + ": empty image '" + texture.string() + "'");
  return std::make_shared<const cv::Mat>(rgb);
}

// tinyobjloader reads a number it cannot parse ("abc", "nan", "1e999") as 0 and
// lets extra or missing components pass, so every numeric statement of the OBJ
// and its MTL files is checked here first: each number must parse completely and
// be finite, colours must lie in [0, 1], and the count must be what the
// statement takes.
std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

struct NumberRule {
  const char* keyword;
  size_t min_count, max_count;
  bool unit_interval;  // a colour: every number in [0, 1]
};

// Returns the names of the MTL files an OBJ text asks for (mtllib).
std::vector<std::string> CheckNumbers(const std::string& text, const std::string& file,
                                      const std::vector<NumberRule>& rules) {
  std::vector<std::string> mtllibs;
  size_t begin = 0, line = 1;
  for (; begin < text.size(); ++line) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string_view row(text.data() + begin, end - begin);
    begin = end + 1;
    if (const size_t hash = row.find('#'); hash != std::string_view::npos)
      row = row.substr(0, hash);
    const std::vector<std::string_view> words = Words(row);
    if (words.empty()) continue;
    const std::string where = file + ":" + std::to_string(line) + ": " + std::string(words[0]);
    if (words[0] == "mtllib") {
      for (size_t k = 1; k < words.size(); ++k) mtllibs.emplace_back(words[k]);
      continue;
    }
    const auto rule = std::find_if(rules.begin(), rules.end(),
                                   [&](const NumberRule& r) { return words[0] == r.keyword; });
    if (rule == rules.end()) continue;
    const size_t count = words.size() - 1;
    if (count < rule->min_count || count > rule->max_count) {
      throw InputError(where + ": expected " + std::to_string(rule->min_count) +
                       (rule->max_count > rule->min_count ? " to " + std::to_string(rule->max_count)
                                                          : std::string()) +
                       " numbers, got " + std::to_string(count));
    }
    for (size_t k = 1; k < words.size(); ++k) {
      double value = 0;
      const char* first = words[k].data();
      const char* last = first + words[k].size();
      if (*first == '+') ++first;  // from_chars takes no leading '+'
      const auto result = std::from_chars(first, last, value);
      if (result.ec != std::errc() || result.ptr != last || !std::isfinite(value)) {
        throw InputError(where + ": expected a finite number, got \"" + std::string(words[k]) +
                         "\"");
      }
      if (rule->unit_interval && !(value >= 0 && value <= 1)) {
        throw InputError(where + ": colour components must be in [0, 1], got " +
                         std::string(words[k]));
      }
    }
  }
  return mtllibs;
}

void CheckObjAndMtlNumbers(const std::filesystem::path& obj_file) {
  // v x y z [w] or v x y z r g b (vertex colours); vt u [v [w]]; vn x y z.
  const std::vector<std::string> mtllibs = CheckNumbers(
      io::ReadTextFile(obj_file), obj_file.string(),
      {{"v", 3, 7, false}, {"vt", 1, 3, false}, {"vn", 3, 3, false}, {"vp", 1, 3, false}});
  for (const std::string& name : mtllibs) {
    const std::filesystem::path mtl = obj_file.parent_path() / name;
    std::error_code error;
    if (!std::filesystem::is_regular_file(mtl, error)) continue;  // reported below
    CheckNumbers(io::ReadTextFile(mtl), mtl.string(),
                 {{"Kd", 3, 3, true},
                  {"Ka", 3, 3, true},
                  {"Ks", 3, 3, true},
                  {"Ke", 3, 3, false},
                  {"Tf", 3, 3, true},
                  {"Ns", 1, 1, false},
                  {"Ni", 1, 1, false},
                  {"d", 1, 1, true},
                  {"Tr", 1, 1, true},
                  {"illum", 1, 1, false}});
  }
}

}  // namespace

std::unique_ptr<Scene> LoadObjScene(const std::filesystem::path& obj_file) {
  const std::string file = obj_file.string();
  if (!std::filesystem::is_regular_file(obj_file)) {
    throw InputError(file + ": no such OBJ file");
  }
  CheckObjAndMtlNumbers(obj_file);
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = obj_file.parent_path().string();
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(file, config)) {
    throw InputError(file + ": malformed OBJ: " + FirstLine(reader.Error()));
  }
  // tinyobjloader reports a missing MTL file only as a warning; for us it is an
  // error (the user asked for those materials).
  std::istringstream warnings(reader.Warning());
  for (std::string line; std::getline(warnings, line);) {
    if (line.find("not found") != std::string::npos ||
        line.find("Failed to") != std::string::npos) {
      // "Material file [ x.mtl ] not found in a path : DIR" -> "... not found in DIR".
      std::string text = FirstLine(line);
      const size_t in_path = text.find(" in a path :");
      if (in_path != std::string::npos) {
        text =
            text.substr(0, in_path) + " (searched " +
            (obj_file.parent_path().empty() ? std::string(".") : obj_file.parent_path().string()) +
            ")";
      }
      throw InputError(file + ": mtllib: " + text);
    }
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const size_t vertex_count = attrib.vertices.size() / 3;
  const size_t texcoord_count = attrib.texcoords.size() / 2;
  for (size_t i = 0; i < attrib.vertices.size(); ++i) {
    if (!std::isfinite(attrib.vertices[i])) {
      throw InputError(file + ": vertex " + std::to_string(i / 3 + 1) + ": non-finite coordinate");
    }
  }

  SceneDescription description;
  description.name = obj_file.stem().string();
  Material fallback;  // material 0: faces without a material
  fallback.base_rgb = {0.75f, 0.75f, 0.75f};
  description.materials.push_back(fallback);
  const std::filesystem::path mtl_dir = obj_file.parent_path();
  for (const tinyobj::material_t& m : reader.GetMaterials()) {
    Material material;
    material.base_rgb =
        Eigen::Vector3f(m.diffuse[0], m.diffuse[1], m.diffuse[2]).cwiseMax(0.0f).cwiseMin(1.0f);
    if (!m.diffuse_texname.empty()) {
      std::filesystem::path texture = m.diffuse_texname;
      if (texture.is_relative()) texture = mtl_dir / texture;
      material.pattern = Pattern::kImage;
      material.image = ReadTexture(obj_file, m.name, texture);
    }
    // illum 0 = "colour on, ambient off": the texture/colour itself, unshaded.
    material.lit = m.illum != 0;
    description.materials.push_back(std::move(material));
  }

  // One Mesh per (shape, material); vertices are per face corner (uvs may differ
  // between faces sharing a position).
  size_t face_total = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    std::map<int, size_t> mesh_of_material;
    const auto& indices = shape.mesh.indices;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      if (shape.mesh.num_face_vertices[f] != 3) {
        throw InputError(file + ": shape '" + shape.name + "' face " + std::to_string(f + 1) +
                         ": could not be triangulated");
      }
      const int material_id = shape.mesh.material_ids.empty() ? -1 : shape.mesh.material_ids[f];
      const int material = material_id < 0 ? 0 : material_id + 1;
      if (material >= static_cast<int>(description.materials.size())) {
        throw InputError(file + ": shape '" + shape.name + "' face " + std::to_string(f + 1) +
                         ": unknown material");
      }
      auto [it, inserted] = mesh_of_material.emplace(material, description.meshes.size());
      if (inserted) {
        Mesh mesh;
        mesh.name = shape.name;
        mesh.material = material;
        description.meshes.push_back(std::move(mesh));
      }
      Mesh& mesh = description.meshes[it->second];
      const int first = static_cast<int>(mesh.positions.size());
      for (int k = 0; k < 3; ++k) {
        const tinyobj::index_t& index = indices[3 * f + k];
        if (index.vertex_index < 0 || static_cast<size_t>(index.vertex_index) >= vertex_count) {
          throw InputError(file + ": shape '" + shape.name + "' face " + std::to_string(f + 1) +
                           ": vertex index " + std::to_string(index.vertex_index + 1) +
                           " out of range (" + std::to_string(vertex_count) + " vertices)");
        }
        const float* v = &attrib.vertices[3 * index.vertex_index];
        mesh.positions.emplace_back(v[0], v[1], v[2]);
        if (index.texcoord_index >= 0) {
          if (static_cast<size_t>(index.texcoord_index) >= texcoord_count) {
            throw InputError(file + ": shape '" + shape.name + "' face " + std::to_string(f + 1) +
                             ": texture coordinate index " +
                             std::to_string(index.texcoord_index + 1) + " out of range");
          }
          const float* t = &attrib.texcoords[2 * index.texcoord_index];
          mesh.uvs.emplace_back(t[0], t[1]);
        } else {
          mesh.uvs.emplace_back(0.0f, 0.0f);
        }
      }
      mesh.triangles.emplace_back(first, first + 1, first + 2);
      ++face_total;
    }
  }
  if (face_total == 0) throw InputError(file + ": no faces");
  return std::make_unique<Scene>(std::move(description));
}

}  // namespace rayspace::scene
