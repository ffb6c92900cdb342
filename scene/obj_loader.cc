// Wavefront OBJ + MTL scenes through tinyobjloader (scene.h: LoadObjScene).
#include <tiny_obj_loader.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "io/image_io.h"
#include "scene/scene.h"

namespace rayspace::scene {
namespace {

std::string FirstLine(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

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
    case 1: cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: rgb = image; break;
    case 4: cv::cvtColor(image, rgb, cv::COLOR_RGBA2RGB); break;
    default:
      throw InputError(where + ": expected a 1, 3 or 4 channel image, '" + texture.string() +
                       "' has " + std::to_string(image.channels()));
  }
  if (rgb.empty()) throw InputError(where + ": empty image '" + texture.string() + "'");
  return std::make_shared<const cv::Mat>(rgb);
}

}  // namespace

std::unique_ptr<Scene> LoadObjScene(const std::filesystem::path& obj_file) {
  const std::string file = obj_file.string();
  if (!std::filesystem::is_regular_file(obj_file)) {
    throw InputError(file + ": no such OBJ file");
  }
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
    if (line.find("not found") != std::string::npos || line.find("Failed to") != std::string::npos) {
      // "Material file [ x.mtl ] not found in a path : DIR" -> "... not found in DIR".
      std::string text = FirstLine(line);
      const size_t in_path = text.find(" in a path :");
      if (in_path != std::string::npos) {
        text = text.substr(0, in_path) + " (searched " +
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
    material.base_rgb = Eigen::Vector3f(m.diffuse[0], m.diffuse[1], m.diffuse[2]).cwiseMax(0.0f).cwiseMin(1.0f);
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
            throw InputError(file + ": shape '" + shape.name + "' face " +
                             std::to_string(f + 1) + ": texture coordinate index " +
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
