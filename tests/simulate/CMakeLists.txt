file(GLOB UMBRELLA_SIMULATE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_simulate SOURCES ${UMBRELLA_SIMULATE_TESTS}
  DEPS umbrella::simulate umbrella::design umbrella::io)
