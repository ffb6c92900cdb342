// `rayspace depth SEQUENCE -o DIR --part K/N` and `... --merge`: the depth stage
// of one sequence spread over N processes (machines sharing a filesystem), with
// the result of a single `rayspace depth SEQUENCE -o DIR` (depth/depth_job.h),
// byte for byte.
//
// Part K of N takes the views [floor((K-1) V / N), floor(K V / N)) of the V views
// (render::PartRange) and writes, into DIR (created if missing; the parts share
// it), only their maps: DIR/depth/<name>.exr and DIR/confidence/<name>.exr, each
// atomically, then its record DIR/parts/depth-K-of-N.json (the part, the SHA-1 of
// the sequence file, the settings, its views' report entries). It computes what
// its views need from the other views (their neighbours' sweeps:
// depth::EstimateDepth with a ViewRange), so each map equals the single run's.
// A rerun of a part replaces that part's files.
//
// The merge, run once every part has finished (the same SEQUENCE, DIR and knobs
// with --merge), checks the records — all N parts present, of this sequence file
// and these settings, every map there — then writes DIR/views.json and
// DIR/report.json as the single run does and removes DIR/parts: DIR then holds
// the very files of a single run.
//
// Errors (InputError, one line, nothing written or removed): a part of a DIR
// that is already merged (DIR/views.json exists), a DIR holding parts of another
// sequence, other settings or another N, a part count above the view count; at
// the merge a part missing or given by another run, or a missing map.
#pragma once

#include <nlohmann/json.hpp>

#include "depth/depth_job.h"
#include "render/parts.h"

namespace rayspace::apps {

struct DepthPartResult {
  render::Range views;    // the part's views [begin, end)
  nlohmann::json report;  // the record written to DIR/parts
};

DepthPartResult RunDepthPart(const depth::DepthJob& job, const render::Part& part);

// The merged result, as depth::RunDepthJob returns it.
depth::DepthJobResult MergeDepthParts(const depth::DepthJob& job);

}  // namespace rayspace::apps
