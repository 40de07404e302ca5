# test_io: every *.cpp here (STEP/STL/DXF/CSV writers and readers; others may add files).
file(GLOB SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
umbrella_add_test(test_io SOURCES ${SRC} DEPS umbrella::io ZLIB::ZLIB umbrella_deps::dxflib LABELS io)
