# The paper's section 4-5 model: layouts, fragments, the ray mesh with ray
# blending (Algorithm 1), the tiling check (Table 2), sampling planes (Ceres).
rayspace_module(rayspace_mosaic DEPS rayspace_scene rayspace_calib rayspace_glc rayspace_io
  Ceres::ceres TBB::tbb)
add_subdirectory(io)
