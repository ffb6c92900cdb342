cmake_minimum_required(VERSION 3.20)
project(rayspace VERSION 0.1.0 LANGUAGES CXX)

# --- Build settings -----------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RAYSPACE_WERROR "Treat compiler warnings as errors" OFF)
option(RAYSPACE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RAYSPACE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(RAYSPACE_BUILD_FUZZERS "Build the libFuzzer harnesses in fuzz/ (clang only)" OFF)

# Warnings for project targets only (third-party headers are SYSTEM includes).
add_library(rayspace_warnings INTERFACE)
target_compile_options(rayspace_warnings INTERFACE -Wall -Wextra -Wpedantic
  -Wno-deprecated-enum-enum-conversion  # OpenCV 4.6 headers under C++20
  # GCC 12 false positives inside Eigen's fixed-size SVD/LU, and on "literal" +
  # std::string (GCC bug 105329); clang (scripts/sanitize.sh) knows neither flag.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(RAYSPACE_WERROR)
  target_compile_options(rayspace_warnings INTERFACE -Werror)
endif()

# --- Dependencies (all Debian packages; see scripts/install-deps.sh) ----------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)  # images go through OpenImageIO
find_package(Ceres REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(PNG REQUIRED)  # io/image_io.cc: quiet handlers for OpenImageIO's libpng structs
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyobjloader REQUIRED)

# Every module folder is one library target whose sources are the folder's .cc
# files; adding a file needs no CMake edit.
function(rayspace_module name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  if(NOT sources)  # a module still being written: headers only
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
    return()
  endif()
  add_library(${name} STATIC ${sources})
  # Also linked into the shared librayspace.so (cli/library.h), so position-independent;
  # -fno-semantic-interposition keeps the code as fast as without (calls between the
  # module's own functions stay direct and inlinable).
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${name} PRIVATE -fno-semantic-interposition)
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE rayspace_warnings)
endfunction()

add_subdirectory(base)
add_subdirectory(io)
add_subdirectory(glc)
add_subdirectory(calib)
add_subdirectory(scene)
add_subdirectory(depth)
add_subdirectory(mosaic)
add_subdirectory(render)
add_subdirectory(lightfield)
add_subdirectory(apps)
add_subdirectory(cli)

if(RAYSPACE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(RAYSPACE_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(RAYSPACE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
