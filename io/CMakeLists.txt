# File plumbing shared by every module: atomic writes, image files (OpenImageIO),
# JSON files with field-naming errors, terminal progress.
rayspace_module(rayspace_io DEPS rayspace_base OpenImageIO::OpenImageIO PNG::PNG ${CMAKE_DL_LIBS}
  ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
