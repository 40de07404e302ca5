// Temporary supports of a deployment plan (see energy.hpp, SupportTerm).
#include "umbrella/core/error.hpp"
#include "umbrella/simulate/energy.hpp"

namespace umbrella::simulate {

double SupportTerm::evaluate(const Model& m, VectorXd* g, Triplets* H) const {
  double total = 0;
  for (const SupportPoint& sp : points_) {
    UMBRELLA_REQUIRE(sp.joint >= 0 && sp.joint < static_cast<int>(m.joints().size()), "support on joint ",
                     sp.joint, ", which does not exist");
    const int d = m.joint_position_dof(sp.joint);
    const Vec3 r = m.x().segment<3>(d) - sp.position;
    total += 0.5 * k_ * r.squaredNorm();
    if (g) g->segment<3>(d) += k_ * r;
    if (H)
      for (int a = 0; a < 3; ++a) H->emplace_back(d + a, d + a, k_);
  }
  return total;
}

}  // namespace umbrella::simulate
