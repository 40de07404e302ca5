umbrella_add_module(simulate
  SOURCES src/placeholder.cpp
  PUBLIC_DEPS umbrella::core)
