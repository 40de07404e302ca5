# Closest-point queries on triangle meshes: the one CGAL AABB tree of the project, behind a pimpl
# (simulate's target surface and fab/scan's registration target both use it).
umbrella_add_module(spatial
  PUBLIC_DEPS umbrella::core
  PRIVATE_DEPS CGAL::CGAL)
