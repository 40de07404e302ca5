# core takes only Eigen and the JSON library (architecture.md); zlib reads gzip files.
umbrella_add_module(core
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS ZLIB::ZLIB)
