# Depth from the images: multi-view stereo over each view's best neighbours.
rayspace_module(rayspace_depth DEPS rayspace_calib rayspace_io ${OpenCV_LIBS} TBB::tbb
  nlohmann_json::nlohmann_json)
