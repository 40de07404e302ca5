umbrella_add_module(design
  PUBLIC_DEPS umbrella::core umbrella::simulate umbrella::io
  PRIVATE_DEPS CGAL::CGAL umbrella_deps::cholmod NLopt::nlopt spdlog::spdlog)
