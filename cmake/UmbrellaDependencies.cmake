# Every third-party dependency is found here. A missing one stops configuration with the
# Debian package that provides it (scripts/install-deps.sh installs them all).

macro(umbrella_require found_var debian_package what)
  if(NOT ${found_var})
    message(FATAL_ERROR "umbrella-fab: ${what} not found. On Debian 12 install it with:\n"
                        "  apt-get install ${debian_package}\n"
                        "(or run scripts/install-deps.sh, which installs every dependency)")
  endif()
endmacro()

find_package(Eigen3 3.3 QUIET NO_MODULE)
umbrella_require(Eigen3_FOUND libeigen3-dev "Eigen3")

find_package(nlohmann_json 3 QUIET)
umbrella_require(nlohmann_json_FOUND nlohmann-json3-dev "nlohmann_json")

find_package(ZLIB QUIET)
umbrella_require(ZLIB_FOUND zlib1g-dev "zlib")

find_package(Threads REQUIRED)
find_package(OpenMP QUIET)

find_package(spdlog QUIET)
umbrella_require(spdlog_FOUND libspdlog-dev "spdlog")

find_package(CLI11 QUIET)
umbrella_require(CLI11_FOUND libcli11-dev "CLI11")

# CHOLMOD has no CMake config in Debian 12.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig)
if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY AND SUITESPARSECONFIG_LIBRARY)
  set(CHOLMOD_FOUND TRUE)
endif()
umbrella_require(CHOLMOD_FOUND libsuitesparse-dev "SuiteSparse CHOLMOD")
if(NOT TARGET umbrella_deps::cholmod)
  add_library(umbrella_deps::cholmod INTERFACE IMPORTED)
  target_include_directories(umbrella_deps::cholmod INTERFACE ${CHOLMOD_INCLUDE_DIR})
  target_link_libraries(umbrella_deps::cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})
endif()

find_path(SPECTRA_INCLUDE_DIR Spectra/SymGEigsShiftSolver.h)
umbrella_require(SPECTRA_INCLUDE_DIR libspectra-dev "Spectra")
if(NOT TARGET umbrella_deps::spectra)
  add_library(umbrella_deps::spectra INTERFACE IMPORTED)
  target_include_directories(umbrella_deps::spectra INTERFACE ${SPECTRA_INCLUDE_DIR})
endif()

find_package(CGAL QUIET)
umbrella_require(CGAL_FOUND "libcgal-dev libgmp-dev libmpfr-dev libboost-dev" "CGAL")

find_package(OpenCASCADE QUIET)
umbrella_require(OpenCASCADE_FOUND
  "libocct-data-exchange-dev libocct-modeling-algorithms-dev libocct-foundation-dev" "OpenCASCADE")

find_package(assimp QUIET)
umbrella_require(assimp_FOUND libassimp-dev "assimp")

find_package(NLopt QUIET)
umbrella_require(NLopt_FOUND libnlopt-cxx-dev "NLopt")

# libnest2d: its CMake config cannot find Clipper on Debian 12, so use the headers directly.
find_path(LIBNEST2D_INCLUDE_DIR libnest2d/libnest2d.hpp)
find_path(POLYCLIPPING_INCLUDE_DIR clipper.hpp PATH_SUFFIXES polyclipping)
find_library(POLYCLIPPING_LIBRARY polyclipping)
umbrella_require(LIBNEST2D_INCLUDE_DIR libnest2d-dev "libnest2d")
umbrella_require(POLYCLIPPING_LIBRARY libpolyclipping-dev "Clipper (polyclipping)")
if(NOT TARGET umbrella_deps::clipper)
  # Third-party headers are SYSTEM includes: a build prints only the project's own warnings.
  add_library(umbrella_deps::clipper INTERFACE IMPORTED)
  target_include_directories(umbrella_deps::clipper SYSTEM INTERFACE ${POLYCLIPPING_INCLUDE_DIR})
  target_link_libraries(umbrella_deps::clipper INTERFACE ${POLYCLIPPING_LIBRARY})
  add_library(umbrella_deps::nest2d INTERFACE IMPORTED)
  target_include_directories(umbrella_deps::nest2d SYSTEM INTERFACE ${LIBNEST2D_INCLUDE_DIR})
  # libnest2d includes Boost headers that Boost 1.74 marks deprecated; their #pragma message notes
  # (printed even for system headers) are silenced by Boost's own switch.
  target_compile_definitions(umbrella_deps::nest2d INTERFACE LIBNEST2D_GEOMETRIES_clipper
                             LIBNEST2D_OPTIMIZER_nlopt LIBNEST2D_THREADING_std BOOST_ALLOW_DEPRECATED_HEADERS)
  target_link_libraries(umbrella_deps::nest2d INTERFACE umbrella_deps::clipper NLopt::nlopt Threads::Threads)
endif()

# lib3mf 1.8 (3MF writer/reader): no CMake config; its .pc file also asks for libzip's dev link,
# which the shared library does not need, so find the library and headers directly.
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf)
find_library(LIB3MF_LIBRARY 3MF)
umbrella_require(LIB3MF_LIBRARY lib3mf-dev "lib3mf")
umbrella_require(LIB3MF_INCLUDE_DIR lib3mf-dev "lib3mf headers")
if(NOT TARGET umbrella_deps::lib3mf)
  add_library(umbrella_deps::lib3mf INTERFACE IMPORTED)
  target_include_directories(umbrella_deps::lib3mf SYSTEM INTERFACE ${LIB3MF_INCLUDE_DIR})
  target_link_libraries(umbrella_deps::lib3mf INTERFACE ${LIB3MF_LIBRARY})
endif()

if(UMBRELLA_BUILD_TESTS)
  find_package(GTest QUIET)
  umbrella_require(GTest_FOUND "libgtest-dev libgmock-dev" "GoogleTest")
  # dxflib: an independent DXF reader for the tests (our own writer produces the files).
  find_path(DXFLIB_INCLUDE_DIR dl_dxf.h PATH_SUFFIXES dxflib)
  find_library(DXFLIB_LIBRARY dxflib)
  umbrella_require(DXFLIB_LIBRARY libdxflib-dev "dxflib")
  if(NOT TARGET umbrella_deps::dxflib)
    add_library(umbrella_deps::dxflib INTERFACE IMPORTED)
    target_include_directories(umbrella_deps::dxflib SYSTEM INTERFACE ${DXFLIB_INCLUDE_DIR})
    target_link_libraries(umbrella_deps::dxflib INTERFACE ${DXFLIB_LIBRARY})
  endif()
endif()
if(UMBRELLA_BUILD_BENCH)
  find_package(benchmark QUIET)
  umbrella_require(benchmark_FOUND libbenchmark-dev "Google Benchmark")
endif()
