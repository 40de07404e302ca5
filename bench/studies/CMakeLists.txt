# umbrella::studies: the one home of study logic. `umbrella-fab bench <study>` (cli/bench*.cpp:
# flags only) and the benchmark programs of bench/ call it. A study runs every case of its design,
# times it in this process and writes its reports (md/csv/json/svg) atomically.
umbrella_add_module(studies
  PUBLIC_DEPS umbrella::core umbrella::io umbrella::simulate umbrella::design umbrella::fab
  PRIVATE_DEPS spdlog::spdlog)
# side_by_side.cpp sets the rod assembly's OpenMP threads for the speed ratios.
if(OpenMP_CXX_FOUND)
  target_link_libraries(umbrella_studies PRIVATE OpenMP::OpenMP_CXX)
endif()
