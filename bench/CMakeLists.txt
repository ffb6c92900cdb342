# Google Benchmark programs: bench/<name>_bench.cc -> <name>_bench. Not run by ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE rayspace_apps rayspace_lightfield rayspace_render rayspace_mosaic_io rayspace_mosaic rayspace_depth rayspace_scene rayspace_calib
    rayspace_glc benchmark::benchmark rayspace_warnings)
endforeach()
