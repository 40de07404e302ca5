# CHOLMOD, Spectra and CGAL stay PRIVATE (used in .cpp files only).
umbrella_add_module(simulate
  PUBLIC_DEPS umbrella::core
  PRIVATE_DEPS umbrella_deps::cholmod umbrella_deps::spectra CGAL::CGAL Threads::Threads spdlog::spdlog)
if(OpenMP_CXX_FOUND)
  target_link_libraries(umbrella_simulate PRIVATE OpenMP::OpenMP_CXX)
endif()
