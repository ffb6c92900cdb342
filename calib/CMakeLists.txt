# Camera models, sequences, importers, path generators, checkerboard calibration.
rayspace_module(rayspace_calib DEPS rayspace_glc rayspace_io Eigen3::Eigen ${OpenCV_LIBS}
  Ceres::ceres nlohmann_json::nlohmann_json)
