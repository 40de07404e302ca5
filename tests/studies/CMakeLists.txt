# test_studies: the studies library (bench/studies): the layout and scan-validation benchmark cores.
file(GLOB SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_studies SOURCES ${SRC} DEPS umbrella::studies umbrella::fab umbrella::design)
# The small designed cap of the fab tests (fab_test_designs.hpp).
target_include_directories(test_studies PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../fab)
