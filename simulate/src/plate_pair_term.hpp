#pragma once
// Private to simulate/: the value and derivatives of a term on one umbrella's two plate-centre
// joints (the actuator of paper §4 and the spacer of the spacer check): 12 variables q_t, ω_t,
// q_b, ω_b, second-order forward AD (rod_kernels.hpp), scattered into the global gradient and
// Hessian. The Hessian gets all 144 entries whatever their value, so that the solver's sparsity
// pattern never changes (an open spacer's block is zero, not missing).
#include "rod_kernels.hpp"
#include "umbrella/simulate/energy.hpp"

namespace umbrella::simulate {

/// `energy(q_t, ω_t, q_b, ω_b)`: a generic callable on ad::V3 of double, ad::D1<12> or ad::D2<12>.
template <typename Energy>
double plate_pair_energy(const Model& m, int top_joint, int bottom_joint, const Energy& energy, VectorXd* g,
                         Triplets* H) {
  const int dt = m.joints()[top_joint].dof, db = m.joints()[bottom_joint].dof;
  const VectorXd& x = m.x();
  if (!g && !H) {
    auto v3 = [&](int d) { return ad::V3<double>(x[d], x[d + 1], x[d + 2]); };
    return energy(v3(dt), v3(dt + 3), v3(db), v3(db + 3));
  }
  const int idx[12] = {dt, dt + 1, dt + 2, dt + 3, dt + 4, dt + 5,
                       db, db + 1, db + 2, db + 3, db + 4, db + 5};
  auto evaluate = [&](auto scalar) {
    using S = decltype(scalar);
    auto var3 = [&](int d, int i) {
      return ad::V3<S>(S::variable(x[d], i), S::variable(x[d + 1], i + 1), S::variable(x[d + 2], i + 2));
    };
    return energy(var3(dt, 0), var3(dt + 3, 3), var3(db, 6), var3(db + 3, 9));
  };
  if (!H) {
    // A gradient alone: first-order arithmetic (ad::D1, the same gradient bit for bit), 12 instead
    // of 144 derivative entries per operation.
    const auto e = evaluate(ad::D1<12>());
    for (int a = 0; a < 12; ++a) (*g)[idx[a]] += e.g[a];
    return e.v;
  }
  const auto e = evaluate(ad::D2<12>());
  if (g)
    for (int a = 0; a < 12; ++a) (*g)[idx[a]] += e.g[a];
  for (int a = 0; a < 12; ++a)
    for (int b = 0; b < 12; ++b) H->emplace_back(idx[a], idx[b], e.h(a, b));
  return e.v;
}

}  // namespace umbrella::simulate
