umbrella_add_module(fab
  SOURCES src/placeholder.cpp
  PUBLIC_DEPS umbrella::core umbrella::io)
