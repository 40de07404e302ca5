#pragma once
// Private to export/src: the OpenCASCADE shape behind io::Solid.
#include <TopoDS_Shape.hxx>

#include "umbrella/io/step_solid.hpp"

namespace umbrella::io {

struct Solid::Impl {
  TopoDS_Shape shape;
  // BRepCheck_Analyzer and volume integration are the expensive queries; a shape never changes
  // after construction, so their results are cached.
  mutable int valid = -1;  // -1 unknown, 0 invalid, 1 valid
  mutable double volume = -1;
};

inline Solid make_solid(const TopoDS_Shape& s) {
  auto impl = std::make_shared<Solid::Impl>();
  impl->shape = s;
  return Solid(impl);
}

}  // namespace umbrella::io
