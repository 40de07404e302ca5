umbrella_add_module(design
  SOURCES src/reference_import.cpp
  PUBLIC_DEPS umbrella::core umbrella::simulate umbrella::io)
