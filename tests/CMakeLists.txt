include(GoogleTest)
# One test executable per module folder: tests/<module>/*_test.cc -> <module>_tests.
# Test data paths: RAYSPACE_SOURCE_DIR points at the checkout (examples/, tests/data).
function(rayspace_test_folder folder)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${folder}_tests ${sources})
  target_link_libraries(${folder}_tests PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main
    rayspace_warnings)
  target_compile_definitions(${folder}_tests PRIVATE
    RAYSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RAYSPACE_BINARY="$<TARGET_FILE:rayspace>")
  add_dependencies(${folder}_tests rayspace)
  gtest_discover_tests(${folder}_tests DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${folder})
endfunction()

rayspace_test_folder(io DEPS rayspace_io)
rayspace_test_folder(glc DEPS rayspace_glc rayspace_glc_io)
rayspace_test_folder(calib DEPS rayspace_calib)
rayspace_test_folder(scene DEPS rayspace_scene)
rayspace_test_folder(depth DEPS rayspace_depth rayspace_scene)
rayspace_test_folder(mosaic DEPS rayspace_mosaic rayspace_mosaic_io)
rayspace_test_folder(render DEPS rayspace_render rayspace_mosaic_io)
rayspace_test_folder(lightfield DEPS rayspace_lightfield)
rayspace_test_folder(apps DEPS rayspace_apps)
rayspace_test_folder(e2e DEPS rayspace_apps)
rayspace_test_folder(cli DEPS rayspace_base)

# The Slurm path on a real single-node cluster started on this machine
# (scripts/slurm_test.sh; exit 77 = this machine cannot run a Slurm node: skipped).
add_test(NAME slurm.single_node_cluster
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/slurm_test.sh $<TARGET_FILE:rayspace>)
set_tests_properties(slurm.single_node_cluster PROPERTIES LABELS slurm SKIP_RETURN_CODE 77
  TIMEOUT 420)

# The SSE2 forms of the copy path's kernel (chosen at run time where the CPU has
# AVX2) against the same expectations: the kernel tests, and the plane proxy
# rows written with the kernel, again without AVX2.
add_test(NAME render.kernels_without_avx2
  COMMAND render_tests --gtest_filter=SourceImage.*:Tiler.*Copy*)
set_tests_properties(render.kernels_without_avx2 PROPERTIES LABELS render
  ENVIRONMENT RAYSPACE_NO_AVX2=1)
add_test(NAME lightfield.kernels_without_avx2
  COMMAND lightfield_tests --gtest_filter=LightFieldTest.SampleSpansRgba*)
set_tests_properties(lightfield.kernels_without_avx2 PROPERTIES LABELS lightfield
  ENVIRONMENT RAYSPACE_NO_AVX2=1)
