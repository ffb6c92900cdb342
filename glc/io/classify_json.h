// JSON form of the `rayspace glc classify` contract.
//
// Input: one case object, or an array of them. A case is
//   {"rays": [R, R, R], "normal": [nx, ny, nz]}
// where every R is either [s, t, u, v] (2PP in input coordinates: uv plane z=0, st
// plane z=1) or {"origin": [x,y,z], "direction": [dx,dy,dz]} (a world ray); all
// three of one kind. "normal" (the planes' normal, default [0,0,1]) is allowed for
// world rays only; other members are ignored.
// Output: the same shape (object or array, same order), each
//   {"type": "xslit", "center": [..], "direction": [..],
//    "slits": [{"point": [..], "direction": [..]}, ...]}
// with only the members that apply (centre for pinhole, direction for
// orthographic, two slits for xslit, one for pushbroom and pencil), in input
// coordinates. With details, also "roots" (depths along the normal from the uv
// plane: 2PP z for [s,t,u,v] input, world distance from the origins' centroid
// plane for world rays), "coefficients" {a, b, c, discriminant} (normalised) and
// "decisions" {name: {value, tolerance, margin}}.
// Errors: InputError "<source>: case <i>: <field>: <problem>" (one line).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "glc/classify.h"
#include "glc/glc.h"

namespace rayspace::glc::io {

struct ClassifyJsonOptions {
  bool details = false;  // roots, coefficients and decision margins too
};

// The GLC of one case; `where` prefixes error messages ("file: case 3: ").
Glc GlcFromJson(const nlohmann::json& case_object, std::string_view where);

// The output object of one classification.
nlohmann::ordered_json ClassificationToJson(const Classification& classification,
                                            const ClassifyJsonOptions& options);

// Classifies every case of `input` (object or array); same shape out.
nlohmann::ordered_json ClassifyJson(const nlohmann::json& input, std::string_view source_name,
                                    const ClassifyJsonOptions& options);

// Classify(glc), or InputError("<where>generators are collinear in ray space ...").
Classification ClassifyCase(const Glc& glc, std::string_view where);

// Applies `per_case(case_object, where)` to `input` (one case object, or an array
// of them) with `where` = "<source>: case <i>: "; same shape out, same order.
nlohmann::ordered_json MapCases(
    const nlohmann::json& input, std::string_view source_name,
    const std::function<nlohmann::ordered_json(const nlohmann::json&, const std::string&)>&
        per_case);

// "<stdin>" for "-", else the path: the source name of error messages.
std::string SourceName(const std::filesystem::path& input);

// Writes `result` as indented JSON atomically to `output`, or to stdout when none.
void WriteResult(const nlohmann::ordered_json& result,
                 const std::optional<std::filesystem::path>& output);

// Reads `input` ("-" = stdin), classifies, and writes the result (indented JSON)
// to `output` atomically, or to stdout when no output is given. Nothing is written
// if any case is invalid.
void ClassifyFile(const std::filesystem::path& input,
                  const std::optional<std::filesystem::path>& output,
                  const ClassifyJsonOptions& options);

}  // namespace rayspace::glc::io
