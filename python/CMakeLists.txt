# The Python module `umbrella_fab`: the libraries behind the CLI, bound with pybind11 (python/src).
# Target umbrella_python (umbrella_fab is the fab library); the module file is umbrella_fab*.so.
# It lands in build/python/ so that `PYTHONPATH=build/python python3 ...` finds it.
file(GLOB UMBRELLA_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (a serial LTO link of the module costs more than it saves).
pybind11_add_module(umbrella_python NO_EXTRAS ${UMBRELLA_PYTHON_SOURCES})
target_link_libraries(umbrella_python PRIVATE umbrella::core umbrella::io umbrella::simulate umbrella::design
                      umbrella::fab spdlog::spdlog Python3::NumPy)
target_compile_definitions(umbrella_python PRIVATE UMBRELLA_VERSION="${PROJECT_VERSION}")
set_target_properties(umbrella_python PROPERTIES OUTPUT_NAME umbrella_fab LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
if(OpenMP_CXX_FOUND)
  target_link_libraries(umbrella_python PRIVATE OpenMP::OpenMP_CXX)  # set_num_threads
endif()
umbrella_set_warnings(umbrella_python)

if(UMBRELLA_BUILD_TESTS)
  # One ctest entry per pytest file, so that `ctest -R python` selects them and they run in
  # parallel. They call the CLI as well (the deployment from Python must equal the CLI's).
  file(GLOB UMBRELLA_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${UMBRELLA_PYTHON_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${test_name} PROPERTIES
      LABELS python
      TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;UMBRELLA_CLI=$<TARGET_FILE:umbrella-fab>;UMBRELLA_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
