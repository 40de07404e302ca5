#pragma once
// Design-rule checks for printing (SLS/MJF PA12): walls, living hinges, clearance between parts
// printed assembled, reported per part with the measured value and pass/fail.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "umbrella/fab/parts/parts.hpp"

namespace umbrella::fab {

struct RuleCheck {
  std::string part;
  std::string rule;  ///< "min_wall", "living_hinge", "socket_floor", "clearance"
  double measured_mm = 0;
  double limit_lo_mm = 0;  ///< required minimum
  double limit_hi_mm = 0;  ///< allowed maximum (0 = none)
  std::string against;     ///< the other part (clearance)
  bool pass = true;
};

struct DesignRuleReport {
  std::vector<RuleCheck> checks;
  double tolerance_mm = 0;  ///< the process tolerance the rules assume (± mm)
  int failures() const;
  nlohmann::json to_json() const;
};

/// Every rule for every part. Clearance is measured in plan between a plate and every beam or
/// plate whose height range overlaps it and that it is not joined to; the required gap grows
/// with part size (DesignRules::required_clearance).
DesignRuleReport check_design_rules(const PartSet& parts, const ProcessProfile& profile);

}  // namespace umbrella::fab
