umbrella_add_module(core
  SOURCES src/design.cpp src/design_json.cpp src/file_util.cpp
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS ZLIB::ZLIB)
