# export/ is the folder, umbrella::io the target (export is a C++ keyword).
umbrella_add_module(export ALIAS io
  SOURCES src/json_io.cpp
  PUBLIC_DEPS umbrella::core)
