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
