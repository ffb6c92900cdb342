# General Linear Cameras: Eigen only.
rayspace_module(rayspace_glc DEPS rayspace_base Eigen3::Eigen)
add_subdirectory(io)
