# Header-only: error types and CHECK. No dependencies, so glc/ stays Eigen-only.
add_library(rayspace_base INTERFACE)
target_include_directories(rayspace_base INTERFACE ${PROJECT_SOURCE_DIR})
