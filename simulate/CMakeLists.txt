# CHOLMOD, Spectra and the closest-point tree stay PRIVATE (used in .cpp files only). CGAL's code
# is in umbrella::spatial; its target stays linked here for its compile options (-frounding-math),
# so that the solver's floating-point code is compiled as before (outputs bit for bit the same).
umbrella_add_module(simulate
  PUBLIC_DEPS umbrella::core
  PRIVATE_DEPS umbrella::spatial umbrella_deps::cholmod umbrella_deps::spectra CGAL::CGAL Threads::Threads
    spdlog::spdlog)
if(OpenMP_CXX_FOUND)
  target_link_libraries(umbrella_simulate PRIVATE OpenMP::OpenMP_CXX)
endif()
