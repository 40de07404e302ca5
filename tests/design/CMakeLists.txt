# test_design: every .cpp in this folder goes into one binary (adding a test file needs no edit here;
# re-run cmake after adding one).
file(GLOB UMBRELLA_TEST_DESIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_design
  SOURCES ${UMBRELLA_TEST_DESIGN_SOURCES}
  DEPS umbrella::design ZLIB::ZLIB
  LABELS design)
