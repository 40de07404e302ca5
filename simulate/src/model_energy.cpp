// The rods' elastic energy (stretching, bending, twisting; paper §3.1) with its gradient and
// Hessian in the reduced variables, its split by kind and by segment, the mass metric, and the
// rest-length gradient used by the design optimisation.
#include <Eigen/Geometry>
#include <cmath>
#include <type_traits>

#include "rod_assembly.hpp"
#include "umbrella/core/error.hpp"
#include "umbrella/simulate/model.hpp"

namespace umbrella::simulate {
using namespace model_detail;

double Model::elastic_energy(VectorXd* gradient, Triplets* hessian, bool lower_only) const {
  const bool derivs = gradient || hessian;
  // Triplets segment s writes in the lower-triangle mode, counted with the same tests the writing
  // loop applies (so the fixed per-segment ranges always match what is written).
  auto lower_triplet_count = [this](int s, const SegmentPlan& plan) {
    const SegmentState& st = segments_[s];
    int count = static_cast<int>(plan.free_entries_lower.size());
    for (int end = 0; end < 2; ++end) {
      const TerminalEdge& te = terminals_[st.terminal[end]];
      int gi[8];
      for (int a = 0; a < 8; ++a) gi[a] = terminal_var_index(*this, te, a);
      for (int b = 0; b < 8; ++b)
        for (int a = 0; a < 8; ++a) count += gi[a] >= gi[b];
      for (int off : plan.near_offset[end])
        for (int a = 0; a < 8; ++a) count += (gi[a] > st.dof + off) + (st.dof + off > gi[a]);
    }
    return count;
  };
  const int num_segments = static_cast<int>(segments_.size());
  std::vector<SegmentPlan> plans;  // one per distinct edge count (normally one)
  std::vector<int> plan_of(segments_.size(), 0);
  std::vector<std::size_t> offset(segments_.size() + 1, 0);
  if (derivs) {
    for (int s = 0; s < num_segments; ++s) {
      const int n = segments_[s].edges;
      int k = 0;
      while (k < static_cast<int>(plans.size()) && plans[k].n != n) ++k;
      if (k == static_cast<int>(plans.size())) plans.push_back(make_plan(n));
      plan_of[s] = k;
      const int count = lower_only ? lower_triplet_count(s, plans[k]) : plans[k].count;
      offset[s + 1] = offset[s] + (hessian ? static_cast<std::size_t>(count) : 0);
    }
  }
  const std::size_t base = hessian ? hessian->size() : 0;
  if (hessian) hessian->resize(base + offset.back());
  Eigen::Triplet<double>* trip = hessian ? hessian->data() + base : nullptr;
  // Joint-variable gradient of every terminal edge (its joint is shared with other segments, so
  // these are summed serially after the parallel loop).
  std::vector<Eigen::Matrix<double, 8, 1>> tgrad(gradient ? terminals_.size() : 0);

  // Segments are independent: each writes only its own free variables, its own terminal edges'
  // gradients, its own triplet range and its own energy, so they are processed in parallel (also
  // for energy values: the line search evaluates them several times per Newton iteration). The
  // energies are summed in segment order afterwards, so every result is independent of the
  // schedule and the thread count.
  std::vector<double> segment_energy(segments_.size(), 0.0);
  auto process = [&](int s, SegmentScratch& sc) {
    double& energy = segment_energy[s];
    {
      const auto& st = segments_[s];
      const int n = st.edges;
      const auto& k = st.stiffness;
      const double rest = st.rest_edge_length;
      auto& V = sc.V;
      auto& th = sc.th;
      V.assign(n + 1, Vec3::Zero());
      th.assign(n, 0.0);
      TerminalDerivs td[2];
      kernels::TerminalOut<double> tv[2];
      for (int e = 0; e < 2; ++e) {
        const TerminalEdge& te = terminals_[st.terminal[e]];
        if (derivs) {
          if (hessian)
            terminal_derivatives_into(td[e], *this, te, x_);
          else
            td[e] = terminal_gradient(*this, te, x_);
          const auto& val = td[e].value;
          tv[e].xa = V3<double>(val[0], val[1], val[2]);
          tv[e].xb = V3<double>(val[3], val[4], val[5]);
          tv[e].theta = val[6];
        } else {
          tv[e] = terminal_value(*this, te, x_);
        }
      }
      V[0] = to_vec(tv[0].xa);
      V[1] = to_vec(tv[0].xb);
      V[n - 1] = to_vec(tv[1].xa);
      V[n] = to_vec(tv[1].xb);
      th[0] = tv[0].theta;
      th[n - 1] = tv[1].theta;
      for (int v = 2; v <= n - 2; ++v) V[v] = x_.segment<3>(st.dof + 3 * (v - 2));
      for (int e = 1; e <= n - 2; ++e) th[e] = x_[st.dof + 3 * (n - 3) + e - 1];

      if (!derivs) {
        for (int e = 0; e < n; ++e) {
          const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                                  : (V[e + 1] - V[e]).norm();
          energy += stretch_energy(l, rest, k.stretch);
        }
        for (int i = 1; i <= n - 1; ++i) {
          const auto bt = kernels::bend_twist(V3<double>::constant(Vec3(V[i] - V[i - 1])),
                                              V3<double>::constant(Vec3(V[i + 1] - V[i])), th[i - 1], th[i],
                                              st.ref_tangent[i - 1], st.ref_director[i - 1],
                                              st.ref_tangent[i], st.ref_director[i], rest, rest, k);
          energy += bt.bend + bt.twist;
        }
        return;
      }

      // Derivatives in full coordinates: gradient gf, Hessian in the band.
      const SegmentPlan& plan = plans[plan_of[s]];
      auto& gf = sc.gf;
      gf.assign(4 * n + 3, 0.0);
      if (hessian) sc.band.reset(n);
      double len_grad[2] = {0, 0}, len_hess[2] = {0, 0};
      for (int e = 0; e < n; ++e) {
        if (e == 0 || e == n - 1) {
          // Terminal edges stretch through their length variable l (exactly |e|).
          const int end = e == 0 ? 0 : 1;
          const double l = x_[terminals_[st.terminal[end]].length_dof];
          energy += stretch_energy(l, rest, k.stretch);
          len_grad[end] = k.stretch * (l / rest - 1.0);
          len_hess[end] = k.stretch / rest;
          continue;
        }
        const Vec3 ev = V[e + 1] - V[e];
        const double l = ev.norm();
        energy += stretch_energy(l, rest, k.stretch);
        const Vec3 t = ev / l;
        const Vec3 ge = k.stretch * (l / rest - 1.0) * t;
        const auto f = stretch_coords(e);
        for (int c = 0; c < 3; ++c) {
          gf[f[c]] -= ge[c];
          gf[f[3 + c]] += ge[c];
        }
        if (hessian) {
          const Eigen::Matrix3d He =
              (k.stretch / rest) * t * t.transpose() +
              (k.stretch * (l / rest - 1.0) / l) * (Eigen::Matrix3d::Identity() - t * t.transpose());
          Eigen::Matrix<double, 6, 6> H6;
          H6 << He, -He, -He, He;
          sc.band.add<6>(plan.stretch_table, 48 * static_cast<std::size_t>(e), H6);
        }
      }
      // Bending and twisting: per-edge frames with derivatives in the edge's 3 variables, then
      // per stencil the dot-product form of rod_kernels.hpp.
      // Second-order frames for a Hessian, first-order ones (the same gradients, bit for bit) for
      // a gradient alone.
      auto stencils = [&](auto& frames) {
        using S3 = typename std::decay_t<decltype(frames)>::value_type::Scalar;
        frames.resize(n);
        for (int e = 0; e < n; ++e) {
          const Vec3 ev = V[e + 1] - V[e];
          const V3<S3> E(S3::variable(ev.x(), 0), S3::variable(ev.y(), 1), S3::variable(ev.z(), 2));
          frames[e] = kernels::edge_frame(E, st.ref_tangent[e], st.ref_director[e]);
        }
        for (int i = 1; i <= n - 1; ++i) {
          Eigen::Matrix<double, 8, 1> g8;
          Eigen::Matrix<double, 8, 8> H8;
          energy += stencil_derivatives(frames[i - 1], frames[i], th[i - 1], th[i], rest, rest, k, g8,
                                        hessian ? &H8 : nullptr);
          Eigen::Matrix<double, 11, 1> g11;
          Eigen::Matrix<double, 11, 11> H11;
          edges_to_vertices(g8, hessian ? &H8 : nullptr, g11, hessian ? &H11 : nullptr);
          const auto f = bend_coords(i);
          for (int a = 0; a < 11; ++a) gf[f[a]] += g11[a];
          if (hessian) sc.band.add<11>(plan.bend_table, 48 * static_cast<std::size_t>(i - 1), H11);
        }
      };
      if (hessian)
        stencils(sc.frames);
      else
        stencils(sc.frames_first_order);

      // Free variables: gradient straight into the global vector (each belongs to one segment).
      if (gradient)
        for (const auto& [f, off] : plan.free_grad) (*gradient)[st.dof + off] += gf[f];
      // Terminal ends: chain rule through the terminal-edge maps, first and second order.
      Eigen::Triplet<double>* out = hessian ? trip + offset[s] : nullptr;
      const double* band = sc.band.data();
      if (hessian)
        for (const auto& en : lower_only ? plan.free_entries_lower : plan.free_entries)
          *out++ = Eigen::Triplet<double>(st.dof + en.row, st.dof + en.col, band[en.band]);
      for (int end = 0; end < 2; ++end) {
        const TerminalEdge& te = terminals_[st.terminal[end]];
        const TerminalDerivs& T = td[end];
        const auto& O = plan.outputs[end];
        Eigen::Matrix<double, 7, 1> go;
        for (int c = 0; c < 7; ++c) go[c] = gf[O[c]];
        if (gradient) {
          tgrad[st.terminal[end]] = T.jac.transpose() * go;
          tgrad[st.terminal[end]][7] += len_grad[end];
        }
        if (!hessian) continue;
        Eigen::Matrix<double, 7, 7> Hoo;
        for (int j = 0; j < 49; ++j) Hoo.data()[j] = band[plan.output_band[end][j]];
        const Eigen::Matrix<double, 8, 7> JtH = T.jac.transpose().lazyProduct(Hoo);
        Eigen::Matrix<double, 8, 8> Rtt = JtH.lazyProduct(T.jac);
        for (int c = 0; c < 7; ++c) Rtt += go[c] * T.hess[c];
        Rtt(7, 7) += len_hess[end];
        int gi[8];
        for (int a = 0; a < 8; ++a) gi[a] = terminal_var_index(*this, te, a);
        for (int b = 0; b < 8; ++b)
          for (int a = 0; a < 8; ++a)
            if (!lower_only || gi[a] >= gi[b]) *out++ = Eigen::Triplet<double>(gi[a], gi[b], Rtt(a, b));
        const auto& nb = plan.near_band[end];
        for (std::size_t j = 0; j < plan.near_offset[end].size(); ++j) {
          Eigen::Matrix<double, 7, 1> hon;
          for (int a = 0; a < 7; ++a) hon[a] = nb[7 * j + a] >= 0 ? band[nb[7 * j + a]] : 0.0;
          const Eigen::Matrix<double, 8, 1> r = T.jac.transpose() * hon;
          const int gv = st.dof + plan.near_offset[end][j];
          for (int a = 0; a < 8; ++a) {
            if (!lower_only || gi[a] > gv) *out++ = Eigen::Triplet<double>(gi[a], gv, r[a]);
            if (!lower_only || gv > gi[a]) *out++ = Eigen::Triplet<double>(gv, gi[a], r[a]);
          }
        }
      }
    }
  };
  parallel_segments(num_segments, [&](int begin, int end) {
    SegmentScratch sc;
    for (int s = begin; s < end; ++s) process(s, sc);
  });
  if (gradient)
    for (std::size_t t = 0; t < terminals_.size(); ++t)
      for (int i = 0; i < 8; ++i) (*gradient)[terminal_var_index(*this, terminals_[t], i)] += tgrad[t][i];
  double energy = 0;
  for (double e : segment_energy) energy += e;
  return energy;
}

std::array<double, 3> Model::elastic_energy_split() const {
  std::array<double, 3> out{0, 0, 0};
  const RodGeometry g = rod_geometry();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const auto& V = g.vertices[s];
    for (int e = 0; e < n; ++e) {
      const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                              : (V[e + 1] - V[e]).norm();
      out[0] += stretch_energy(l, st.rest_edge_length, st.stiffness.stretch);
    }
    for (int i = 1; i <= n - 1; ++i) {
      auto theta = [&](int e) -> double {
        if (e == 0 || e == n - 1) {
          const auto tv = terminal_value(*this, terminals_[st.terminal[e == 0 ? 0 : 1]], x_);
          return tv.theta;
        }
        return x_[st.dof + 3 * (n - 3) + e - 1];
      };
      const auto bt = kernels::bend_twist(
          V3<double>::constant(Vec3(V[i] - V[i - 1])), V3<double>::constant(Vec3(V[i + 1] - V[i])),
          theta(i - 1), theta(i), st.ref_tangent[i - 1], st.ref_director[i - 1], st.ref_tangent[i],
          st.ref_director[i], st.rest_edge_length, st.rest_edge_length, st.stiffness);
      out[1] += bt.bend;
      out[2] += bt.twist;
    }
  }
  return out;
}

void Model::mass_metric(Triplets& out, bool consistent) const {
  // The metric needs the terminal maps' Jacobians only: first-order arithmetic (the same Jacobians).
  std::vector<Eigen::Matrix<double, 7, 8>> jac;
  jac.reserve(terminals_.size());
  for (const auto& te : terminals_) jac.push_back(terminal_gradient(*this, te, x_).jac);
  std::vector<Eigen::Matrix<double, 7, 1>> unused(terminals_.size(), Eigen::Matrix<double, 7, 1>::Zero());
  ReducedAccumulator acc(*this, &jac, nullptr, &out, &unused);
  const RodGeometry geo = consistent ? rod_geometry() : RodGeometry{};
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const double le = st.rest_edge_length;
    const double mv = st.stiffness.area * le;
    const double Ith = le * (st.stiffness.inertia1 + st.stiffness.inertia2);
    if (!consistent) {
      for (int v = 0; v <= n; ++v) {
        const double m = (v == 0 || v == n) ? 0.5 * mv : mv;  // ½ρAℓ̄ from each adjacent edge
        std::array<FullVar, 3> vars{vertex_var(st, v, 0), vertex_var(st, v, 1), vertex_var(st, v, 2)};
        const Eigen::Matrix3d M = m * Eigen::Matrix3d::Identity();
        acc.add<3>(vars, Eigen::Vector3d::Zero(), &M);
      }
    } else {
      for (int e = 0; e < n; ++e) {
        // Translational part of a linear element, plus the rotation of the cross-section that a
        // transverse velocity difference of the two vertices implies.
        const Vec3& d1 = geo.d1[s][e];
        const Vec3& d2 = geo.d2[s][e];
        const Eigen::Matrix3d rot = (1.0 / le) * (st.stiffness.inertia1 * d2 * d2.transpose() +
                                                  st.stiffness.inertia2 * d1 * d1.transpose());
        const Eigen::Matrix3d diag = (mv / 3.0) * Eigen::Matrix3d::Identity() + rot;
        const Eigen::Matrix3d off = (mv / 6.0) * Eigen::Matrix3d::Identity() - rot;
        Eigen::Matrix<double, 6, 6> M;
        M << diag, off, off, diag;
        std::array<FullVar, 6> vars{vertex_var(st, e, 0),     vertex_var(st, e, 1),
                                    vertex_var(st, e, 2),     vertex_var(st, e + 1, 0),
                                    vertex_var(st, e + 1, 1), vertex_var(st, e + 1, 2)};
        acc.add<6>(vars, Eigen::Matrix<double, 6, 1>::Zero(), &M);
      }
    }
    for (int e = 0; e < n; ++e) {
      std::array<FullVar, 1> vars{theta_var(st, e)};
      const Eigen::Matrix<double, 1, 1> M = Eigen::Matrix<double, 1, 1>::Constant(Ith);
      acc.add<1>(vars, Eigen::Matrix<double, 1, 1>::Zero(), &M);
    }
  }
}

std::vector<std::array<double, 3>> Model::elastic_energy_per_segment() const {
  std::vector<std::array<double, 3>> out(segments_.size(), {0.0, 0.0, 0.0});
  const RodGeometry g = rod_geometry();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const auto& V = g.vertices[s];
    const double rest = st.rest_edge_length;
    std::vector<double> th(n, 0.0);
    th[0] = terminal_value(*this, terminals_[st.terminal[0]], x_).theta;
    th[n - 1] = terminal_value(*this, terminals_[st.terminal[1]], x_).theta;
    for (int e = 1; e <= n - 2; ++e) th[e] = x_[st.dof + 3 * (n - 3) + e - 1];
    for (int e = 0; e < n; ++e) {
      const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                              : (V[e + 1] - V[e]).norm();
      out[s][0] += stretch_energy(l, rest, st.stiffness.stretch);
    }
    for (int i = 1; i <= n - 1; ++i) {
      const auto bt = kernels::bend_twist(V3<double>::constant(Vec3(V[i] - V[i - 1])),
                                          V3<double>::constant(Vec3(V[i + 1] - V[i])), th[i - 1], th[i],
                                          st.ref_tangent[i - 1], st.ref_director[i - 1], st.ref_tangent[i],
                                          st.ref_director[i], rest, rest, st.stiffness);
      out[s][1] += bt.bend;
      out[s][2] += bt.twist;
    }
  }
  return out;
}

VectorXd Model::elastic_energy_rest_length_gradient() const {
  VectorXd dE = VectorXd::Zero(static_cast<int>(segments_.size()));
  const RodGeometry g = rod_geometry();
  const auto split = elastic_energy_per_segment();
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& st = segments_[s];
    const int n = st.edges;
    const double rest = st.rest_edge_length;
    const auto& V = g.vertices[s];
    // Stretching: d/dℓ̄ [½k s² ℓ̄] with s = l/ℓ̄ − 1 is ½k s² − k s (s + 1) = −½k s² − k s.
    double d_stretch = 0;
    for (int e = 0; e < n; ++e) {
      const double l = (e == 0 || e == n - 1) ? x_[terminals_[st.terminal[e == 0 ? 0 : 1]].length_dof]
                                              : (V[e + 1] - V[e]).norm();
      const double strain = l / rest - 1.0;
      d_stretch += -0.5 * st.stiffness.stretch * strain * strain - st.stiffness.stretch * strain;
    }
    // Bending ∝ ℓ̄/(2ℓ̄)² = 1/(4ℓ̄) and twisting ∝ 1/(2ℓ̄) per stencil: both give −E/ℓ̄.
    const double d_bend_twist = -(split[s][1] + split[s][2]) / rest;
    dE[static_cast<int>(s)] = (d_stretch + d_bend_twist) / (n - 1);
  }
  return dE;
}

}  // namespace umbrella::simulate
