# export/ is the folder, umbrella::io the target (export is a C++ keyword).
# OpenCASCADE, assimp, lib3mf and Clipper stay PRIVATE: public headers expose only project types.
umbrella_add_module(export ALIAS io
  PUBLIC_DEPS umbrella::core
  PRIVATE_DEPS assimp::assimp umbrella_deps::clipper umbrella_deps::lib3mf ZLIB::ZLIB
    TKernel TKMath TKG2d TKG3d TKGeomBase TKGeomAlgo TKBRep TKTopAlgo TKPrim TKBO TKBool TKShHealing
    TKMesh TKSTL TKXSBase TKSTEP TKSTEPBase TKSTEPAttr TKSTEP209 TKXDESTEP TKXCAF TKLCAF TKCAF TKCDF TKVCAF TKService TKV3d)
target_include_directories(umbrella_io SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
# The STEP header names the program and its version (FILE_NAME originating system).
target_compile_definitions(umbrella_io PRIVATE UMBRELLA_VERSION="${PROJECT_VERSION}")
# report.html's 3D view runs three.js (Debian libjs-three, r111) and its OrbitControls, inlined
# into the page so that it opens offline. The files are embedded into the library at configure
# time (about 0.9 MB), so a copied binary writes the same report without the package installed.
find_file(UMBRELLA_THREE_JS three.min.js PATHS /usr/share/javascript/three PATH_SUFFIXES build NO_DEFAULT_PATH)
find_file(UMBRELLA_THREE_ORBIT_JS OrbitControls.js PATHS /usr/share/javascript/three/examples/js/controls
  NO_DEFAULT_PATH)
if(NOT UMBRELLA_THREE_JS OR NOT UMBRELLA_THREE_ORBIT_JS)
  message(FATAL_ERROR "three.js not found (/usr/share/javascript/three/three.min.js and "
    "examples/js/controls/OrbitControls.js): install the Debian package libjs-three "
    "(scripts/install-deps.sh does), or set UMBRELLA_THREE_JS and UMBRELLA_THREE_ORBIT_JS")
endif()
include(EmbedFiles)
umbrella_embed_files(${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp umbrella::io::assets
  three_js ${UMBRELLA_THREE_JS} orbit_controls_js ${UMBRELLA_THREE_ORBIT_JS})
target_sources(umbrella_io PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
