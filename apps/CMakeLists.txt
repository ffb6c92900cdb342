# Pipelines over the libraries: render job, demo, faux animation, trade sweeps.
# They own the file formats of their inputs and reports. PLplot (pkg-config
# "plplot", Debian libplplot-dev) draws the trade plot. OpenCV's videoio (FFmpeg
# backend) writes the animation's H.264 MP4.
if(NOT TARGET opencv_videoio)
  message(FATAL_ERROR "OpenCV videoio not found (Debian: libopencv-videoio-dev)")
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
rayspace_module(rayspace_apps DEPS rayspace_lightfield rayspace_render rayspace_mosaic_io
  rayspace_mosaic rayspace_depth rayspace_scene rayspace_calib rayspace_io Ceres::ceres TBB::tbb
  OpenImageIO::OpenImageIO ${OpenCV_LIBS} opencv_videoio nlohmann_json::nlohmann_json PkgConfig::PLPLOT)
