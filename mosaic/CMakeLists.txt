# Layouts, ray blending (Algorithm 1), tiling rules, the GLC tiler, the demo.
rayspace_module(rayspace_mosaic DEPS rayspace_scene rayspace_calib rayspace_glc rayspace_io
  Ceres::ceres TBB::tbb OpenImageIO::OpenImageIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
