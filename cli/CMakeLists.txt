# The `rayspace` executable: a table of subcommands, one file each.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(rayspace ${cli_sources})
target_link_libraries(rayspace PRIVATE rayspace_apps rayspace_mosaic rayspace_depth rayspace_scene rayspace_calib
  rayspace_glc_io rayspace_glc rayspace_io CLI11::CLI11 TBB::tbb ${OpenCV_LIBS}
  OpenImageIO::OpenImageIO rayspace_warnings)
