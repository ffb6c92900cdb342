# JSON form of rays and GLC classifications (the `rayspace glc classify` contract).
rayspace_module(rayspace_glc_io DEPS rayspace_glc rayspace_io nlohmann_json::nlohmann_json)
