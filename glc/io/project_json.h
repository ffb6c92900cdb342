// JSON form of the `rayspace glc project` contract.
//
// Input: one case object, or an array of them: a `glc classify` case (see
// classify_json.h) plus
//   "points": [[x, y, z], ...]
// in the case's input coordinates (world for {origin, direction} rays; for
// [s, t, u, v] rays the planes' coordinates, uv plane z=0, st plane z=1).
// Output: the same shape, each {"type": "<GLC type>", "projections": [P, ...]},
// one P per point in order:
//   {"point": [..], "status": "unique", "a": a, "b": b,
//    "ray": {"origin": [..], "direction": [..]}, "stuv": [s, t, u, v]}
//       the ray RayAt(a, b) in input coordinates (origin on the uv plane,
//       direction = st point - uv point); "stuv" only for [s, t, u, v] input;
//   {"point": [..], "status": "singular", "on": "center" | "slit" | "epi_plane",
//    "slit": i}
//       many rays pass through the point; "slit" (index into the `glc classify`
//       "slits") only for "on": "slit";
//   {"point": [..], "status": "no_ray"}
//       no ray of the GLC passes through it (at a slit's or centre's depth but off
//       it, or off an EPI's plane).
// Errors: InputError "<source>: case <i>: <field>: <problem>" (one line).
#pragma once

#include <filesystem>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "glc/project.h"

namespace rayspace::glc::io {

// The output object of one point's projection; `two_plane` adds "stuv".
nlohmann::ordered_json PointProjectionToJson(const Glc& glc, const Eigen::Vector3d& point,
                                             const PointProjection& projection, bool two_plane);

// Projects the points of every case of `input` (object or array); same shape out.
nlohmann::ordered_json ProjectJson(const nlohmann::json& input, std::string_view source_name);

// Reads `input` ("-" = stdin), projects, and writes the result (indented JSON)
// to `output` atomically, or to stdout when no output is given. Nothing is written
// if any case is invalid.
void ProjectFile(const std::filesystem::path& input,
                 const std::optional<std::filesystem::path>& output);

}  // namespace rayspace::glc::io
