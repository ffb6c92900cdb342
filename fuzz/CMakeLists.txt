# libFuzzer harnesses, one per parser (docs/reliability.md). Built only with clang
# and -DRAYSPACE_BUILD_FUZZERS=ON (scripts/sanitize.sh does both); the libraries
# are then compiled with -fsanitize=fuzzer-no-link so the fuzzers see coverage.
set(rayspace_fuzzers
  sequence_json:rayspace_calib
  classify_json:rayspace_glc_io
  nerf:rayspace_calib
  opencv_yaml:rayspace_calib
  colmap_text:rayspace_calib
  colmap_binary:rayspace_calib
  obj:rayspace_scene
  image_header:rayspace_io
  layout_json:rayspace_mosaic_io
  animation_spec:rayspace_apps)
foreach(entry IN LISTS rayspace_fuzzers)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 library)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE ${library})
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
endforeach()
