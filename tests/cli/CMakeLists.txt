# test_cli: end-to-end tests that run the built umbrella-fab (path in UMBRELLA_CLI).
file(GLOB UMBRELLA_TEST_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_cli
  SOURCES ${UMBRELLA_TEST_CLI_SOURCES}
  DEPS umbrella::core umbrella::io umbrella::fab ZLIB::ZLIB
  LABELS cli)
# Building the tests builds the program they run.
add_dependencies(test_cli umbrella-fab)
