# Layout files, tiling reports and the layout map (file formats of the model).
rayspace_module(rayspace_mosaic_io DEPS rayspace_mosaic rayspace_io nlohmann_json::nlohmann_json
  ${OpenCV_LIBS})
