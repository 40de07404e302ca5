# test_fab: every *.cpp here (parts, toolpaths, nesting, scan validation).
file(GLOB SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_fab SOURCES ${SRC} DEPS umbrella::fab umbrella::design umbrella_deps::dxflib)
