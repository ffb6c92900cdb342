# The light field radiance source: view selection, depth proxies, source images.
# One concept per file (every .cc here is compiled); light_field_impl.h lists them.
rayspace_module(rayspace_lightfield DEPS rayspace_render rayspace_depth rayspace_calib rayspace_scene
  rayspace_io TBB::tbb ${OpenCV_LIBS})
