# Pipelines over the libraries: render job, demo, faux animation. They own the
# file formats of their inputs and reports.
rayspace_module(rayspace_apps DEPS rayspace_lightfield rayspace_render rayspace_mosaic_io
  rayspace_mosaic rayspace_scene rayspace_calib rayspace_io Ceres::ceres TBB::tbb
  OpenImageIO::OpenImageIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
