file(GLOB UMBRELLA_SIMULATE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_simulate SOURCES ${UMBRELLA_SIMULATE_TESTS}
  DEPS umbrella::simulate umbrella::design umbrella::io)
# test_rod_kernels.cpp checks the hand-derived stencil derivatives against forward-mode AD of the
# same templated kernels, which live in the module's private headers.
target_include_directories(test_simulate PRIVATE ${PROJECT_SOURCE_DIR}/simulate/src)
