# Pipelines over the libraries: render job, demo, faux animation, trade sweeps.
# They own the file formats of their inputs and reports. PLplot (pkg-config
# "plplot", Debian libplplot-dev) draws the trade plot.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
rayspace_module(rayspace_apps DEPS rayspace_lightfield rayspace_render rayspace_mosaic_io
  rayspace_mosaic rayspace_scene rayspace_calib rayspace_io Ceres::ceres TBB::tbb
  OpenImageIO::OpenImageIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json PkgConfig::PLPLOT)
