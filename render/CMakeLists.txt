# The GLC tiler: rasterises a ray mesh against a radiance source, copy path,
# strip writer.
rayspace_module(rayspace_render DEPS rayspace_mosaic rayspace_scene rayspace_io TBB::tbb
  OpenImageIO::OpenImageIO ${OpenCV_LIBS})
