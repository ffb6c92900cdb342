// How many views each ray blends, when the layout leaves it to the renderer
// ("views": "auto"): the smallest k for which one view more no longer changes the
// answer. Model only what the scene requires: with depth maps that agree, the
// best view alone already gives the colour the blend would (k = 1 renders about
// twice as fast as k = 2); with a proxy that misses the scene's relief, the
// views disagree and blending hides the seams between them.
//
// The test, on rays the light field answers (the mesh's ray-looked-up
// triangles; copied triangles never consult it): for k = 1, 2, ..., the RMS over
// the probe rays and channels of the colour difference between blending k and
// k + 1 views; the first k whose difference is at most kViewsTolerance is
// chosen, or kMaxAutoViews when none is. Probe rays: four per triangle at fixed
// barycentric points (its centroid and the points halfway from it to each
// vertex), of every ray triangle or of an even subset of at most kMaxProbeRays.
// Deterministic: the same mesh and sequence give the same choice.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/sequence.h"
#include "lightfield/light_field.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::apps {

inline constexpr int kMaxAutoViews = 4;
inline constexpr size_t kMaxProbeRays = 4096;
// One 8-bit level: adding a view changes the answer by less than the output
// can show.
inline constexpr double kViewsTolerance = 2.0 / 255.0;

struct ViewsChoice {
  int views = 1;
  std::string reason;               // one sentence for the report
  std::vector<double> rms_to_next;  // [k - 1]: RMS(k views vs k + 1), as far as tested
  size_t probe_rays = 0;            // rays both blends answered
};

// The rays `field` would answer in `mesh` (use_copy_path: the render copies the
// copy triangles) probed as described above; `field` is left with the chosen k
// (LightField::SetViews: its decoded images serve the render). No ray triangle:
// k = 1 ("nothing is looked up").
ViewsChoice ChooseViewsPerRay(const mosaic::RayMesh& mesh, bool use_copy_path,
                              lightfield::LightField* field);

// {"chosen": k, "reason", "rms_to_next": [...], "probe_rays", "tolerance"}.
nlohmann::json ToJson(const ViewsChoice& choice);

}  // namespace rayspace::apps
