# test_core: the design model, its JSON file and the file helpers. The realistic designs come from
# the bundled reference files, so this binary also links the importer (umbrella::design).
file(GLOB UMBRELLA_TEST_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_core
  SOURCES ${UMBRELLA_TEST_CORE_SOURCES}
  DEPS umbrella::core umbrella::design ZLIB::ZLIB
  LABELS core)
