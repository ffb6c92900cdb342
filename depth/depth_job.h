// `rayspace depth SEQUENCE -o DIR`: estimates depth for every view of a sequence
// file (estimate.h) and writes
//   DIR/depth/<name>.exr       float z along the optical axis (m), 0 = unknown
//   DIR/confidence/<name>.exr  float share of the neighbours confirming, in [0, 1]
//   DIR/views.json             the input sequence with each view's "depth" and
//                              "confidence" set; every path relative to this file;
//                              the images referenced where they are
//   DIR/report.json            per view: neighbours, depth range, coverage
// <name> is the view id with characters outside [A-Za-z0-9._-] replaced by '_'
// (and the id's image extension, if any, dropped), made unique by the view index
// if needed. The input file and the images are never written.
// DIR must not exist or be an empty directory. Everything is written into a
// staging folder beside DIR (".DIR.partial-<pid>") and renamed into place at the
// end, so a failed run leaves nothing behind.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/sequence.h"
#include "depth/estimate.h"

namespace rayspace::depth {

struct DepthJob {
  std::filesystem::path sequence;  // views.json (calib/sequence.h)
  std::filesystem::path output;    // DIR
  DepthOptions options;
};

struct DepthJobResult {
  calib::Sequence sequence;  // as written to DIR/views.json (absolute paths)
  nlohmann::json report;
};

// Throws InputError (nothing written) for bad options, an unusable DIR, an
// invalid sequence, or anything EstimateDepth rejects.
DepthJobResult RunDepthJob(const DepthJob& job);

// The pieces of DIR, shared with the parts of one run over several machines
// (apps/depth_parts.h):
// <name> of every view (see the file comment), in view order.
std::vector<std::string> DepthFileStems(const calib::Sequence& sequence);
// DIR/depth/<name>.exr and DIR/confidence/<name>.exr.
std::filesystem::path DepthMapPath(const std::filesystem::path& dir, const std::string& stem);
std::filesystem::path ConfidenceMapPath(const std::filesystem::path& dir, const std::string& stem);
// The knobs that change the maps, as views.json's metadata "depth" records them.
nlohmann::json DepthSettings(const DepthOptions& options);
// Writes both maps of `view` (float EXR).
void WriteViewMaps(const ViewDepth& view, const std::filesystem::path& depth_file,
                   const std::filesystem::path& confidence_file);

}  // namespace rayspace::depth
