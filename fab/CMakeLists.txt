# fab never runs the solver (docs/architecture.md): it depends on spatial, export and core only.
# One target, sources by trade: parts/ (part outlines and solids, profiles, design rules, BOM),
# cnc/ (DXF sheets, toolpaths, G-code), layout/ (nesting on sheets and beds), scan/ (scan
# validation); exporter.cpp ties parts and cnc into `export`. libnest2d is included by layout/ only,
# OpenCASCADE through io::Solid by parts/ and exporter.cpp.
file(GLOB UMBRELLA_FAB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/parts/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cnc/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/layout/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/scan/*.cpp)
umbrella_add_module(fab
  SOURCES ${UMBRELLA_FAB_SOURCES}
  PUBLIC_DEPS umbrella::core umbrella::io
  # CGAL's code is in umbrella::spatial; its target stays for its compile options (-frounding-math)
  # so that fab's floating-point code is compiled as before (outputs bit for bit the same).
  PRIVATE_DEPS umbrella::spatial umbrella_deps::clipper umbrella_deps::nest2d CGAL::CGAL spdlog::spdlog
    TKernel TKMath TKG2d TKG3d TKGeomBase TKGeomAlgo TKBRep TKTopAlgo TKPrim TKBO TKBool TKShHealing
    TKMesh TKFillet TKOffset TKFeat)
target_include_directories(umbrella_fab SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
# Shipped process profiles (fab/profiles/*.json) are found through this path (issue #6).
target_compile_definitions(umbrella_fab PRIVATE UMBRELLA_FAB_PROFILE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/profiles")
