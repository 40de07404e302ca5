# test_spatial: the closest-point tree against exhaustive search.
umbrella_add_test(test_spatial SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/triangle_tree_test.cpp DEPS umbrella::spatial)
