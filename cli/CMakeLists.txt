# The CLI is two files in this folder (see cli/library.h):
#   rayspace        the executable: main.cc, the command table and the commands' options
#                   (*_command.cc), library.cc. It links CLI11 and header-only code only,
#                   so --version and --help do not load OpenCV, OpenImageIO, Ceres, Embree.
#   librayspace.so  every module and the third-party libraries (library_calls.cc), loaded
#                   by the executable when a command runs.
# Building the target `rayspace` builds both.
add_library(rayspace_library SHARED library_calls.cc)
set_target_properties(rayspace_library PROPERTIES OUTPUT_NAME rayspace)
target_link_libraries(rayspace_library PRIVATE rayspace_apps rayspace_mosaic rayspace_depth rayspace_scene rayspace_calib
  rayspace_glc_io rayspace_glc rayspace_io TBB::tbb ${OpenCV_LIBS} OpenImageIO::OpenImageIO
  rayspace_warnings)
# Export only what cli/librayspace.map names (the table, and the libpng error hook
# of io/image_io.cc): the modules' own symbols are bound inside the library at link
# time instead of looked up when it is loaded.
set_target_properties(rayspace_library PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/librayspace.map)
target_link_options(rayspace_library PRIVATE
  LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/librayspace.map)

file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cc)
add_executable(rayspace main.cc library.cc ${cli_sources})
# The modules' headers (their options structs) without linking the modules: the
# project's own folder, and the third-party include folders as SYSTEM as usual.
string(REGEX REPLACE "([][+.*?()^$|\\])" "\\\\\\1" project_dir_regex "${PROJECT_SOURCE_DIR}")
target_include_directories(rayspace PRIVATE ${PROJECT_SOURCE_DIR})
foreach(target rayspace_apps rayspace_depth rayspace_glc_io)
  set(includes $<TARGET_PROPERTY:${target},INTERFACE_INCLUDE_DIRECTORIES>)
  target_include_directories(rayspace SYSTEM PRIVATE
    $<FILTER:${includes},EXCLUDE,^${project_dir_regex}$>)
  target_compile_definitions(rayspace PRIVATE
    $<TARGET_PROPERTY:${target},INTERFACE_COMPILE_DEFINITIONS>)
endforeach()
target_link_libraries(rayspace PRIVATE CLI11::CLI11 ${CMAKE_DL_LIBS} rayspace_warnings)
add_dependencies(rayspace rayspace_library)
