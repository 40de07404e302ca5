cmake_minimum_required(VERSION 3.25)

# Prefer ccache when present: rebuilds on two cores stay fast.
find_program(UMBRELLA_CCACHE ccache)
if(UMBRELLA_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${UMBRELLA_CCACHE}")
endif()

project(umbrella-fab VERSION 0.1.0 LANGUAGES CXX)

# C++17 on purpose: libnest2d's headers do not compile as C++20 with GCC 12.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(UMBRELLA_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(UMBRELLA_BUILD_TESTS "Build the test binaries" ON)
option(UMBRELLA_BUILD_BENCH "Build the benchmarks" ON)
option(UMBRELLA_SANITIZE "Build with ASan/UBSan" OFF)
option(UMBRELLA_BUILD_PYTHON "Build the Python module umbrella_fab (when Python 3 and pybind11 are found)" ON)

# Position-independent code everywhere: the static libraries are linked into the Python module
# (a shared object) as well as into the programs.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(UmbrellaDependencies)
include(UmbrellaModule)

add_subdirectory(core)
add_subdirectory(spatial)
add_subdirectory(export)
add_subdirectory(simulate)
add_subdirectory(design)
add_subdirectory(fab)
# The studies library (not the benchmark programs): `umbrella-fab bench` needs it.
add_subdirectory(bench/studies)
add_subdirectory(cli)
add_subdirectory(samples)

if(UMBRELLA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UMBRELLA_BUILD_PYTHON)
  # Debian's interpreter, the one python3-numpy and pybind11-dev are installed for, unless told
  # otherwise (-DPython3_EXECUTABLE=...): another python3 first on PATH (pyenv, a venv) often
  # lacks NumPy. Python3 before pybind11: pybind11 then uses the same interpreter.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development NumPy)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "Python module umbrella_fab not built: needs python3-dev, python3-numpy and pybind11-dev")
  endif()
endif()
if(UMBRELLA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
