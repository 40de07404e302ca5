// make_samples: regenerates the target surfaces in samples/targets/ (OBJ, millimetres).
//   make_samples [OUTPUT_DIR]      (default: samples/targets of the source tree)
// Every surface is a disk-like mesh of 6·24² = 3456 triangles at a size a user would print.
#include <cstdio>
#include <exception>
#include <string>

#include "umbrella/design/sample_surfaces.hpp"
#include "umbrella/io/mesh_io.hpp"

int main(int argc, char** argv) {
  namespace d = umbrella::design;
  const std::string dir = argc > 1 ? argv[1] : std::string(UMBRELLA_SAMPLES_DIR) + "/targets";
  if (argc > 2 || (argc == 2 && (std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help"))) {
    std::printf("usage: make_samples [OUTPUT_DIR]\n");
    return 1;
  }
  try {
    const int rings = 24;
    struct Sample {
      const char* name;
      umbrella::core::TriangleMesh mesh;
    };
    const Sample samples[] = {
        {"hemisphere", d::spherical_cap(600.0, 0.5, rings)},  // 600 mm across, 300 mm high
        {"cap_0.3", d::spherical_cap(500.0, 0.3, rings)},     // caps: height / diameter of the sphere
        {"cap_0.5", d::spherical_cap(500.0, 0.5, rings)},
        {"cap_0.7", d::spherical_cap(500.0, 0.7, rings)},
        {"cap_0.9", d::spherical_cap(500.0, 0.9, rings)},
        {"saddle", d::saddle(600.0, 120.0, rings)},   // z = ±120 mm at the rim
        {"hills", d::hills(800.0, 120.0, 2, rings)},  // two humps across 800 mm
    };
    for (const auto& s : samples) {
      const std::string path = dir + "/" + s.name + ".obj";
      umbrella::io::write_triangle_mesh(path, s.mesh);
      std::printf("%s: %zu vertices, %zu triangles\n", path.c_str(), s.mesh.vertices.size(),
                  s.mesh.faces.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_samples: %s\n", e.what());
    return 2;
  }
  return 0;
}
