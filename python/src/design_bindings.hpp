#pragma once
// The Python Design: a core::Design plus, for a design made from a target here, what the
// initialisation reported (summary, flat map).
#include <memory>

#include "umbrella/core/design.hpp"
#include "umbrella/design/from_target.hpp"

namespace umbrella::python {

struct PyDesign {
  core::Design design;
  std::shared_ptr<const design::DesignResult> origin;  ///< set by Design.from_target only
};

}  // namespace umbrella::python
