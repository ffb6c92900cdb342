# Ray-traced scenes (Embree), procedural scenes, synthetic sequences, radiance sources.
rayspace_module(rayspace_scene DEPS rayspace_calib rayspace_glc rayspace_io embree TBB::tbb
  tinyobjloader::tinyobjloader OpenImageIO::OpenImageIO ${OpenCV_LIBS})
