# One GoogleTest binary per module (plus the CLI end-to-end tests). Test data lives in
# data/reference (a copy of the authors' designs, with their licence) and is found through
# UMBRELLA_DATA_DIR; nothing here reads ../shared.
include(GoogleTest)
add_library(umbrella_test_support INTERFACE)
target_include_directories(umbrella_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(umbrella_test_support INTERFACE
  UMBRELLA_DATA_DIR="${PROJECT_SOURCE_DIR}/data/reference"
  UMBRELLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UMBRELLA_CLI="$<TARGET_FILE:umbrella-fab>")
target_link_libraries(umbrella_test_support INTERFACE GTest::gtest GTest::gtest_main)

function(umbrella_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE umbrella_test_support ${ARG_DEPS})
  umbrella_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

foreach(sub core spatial io simulate design fab studies cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
