// run_height_optimization: the outer loop of the design optimisation. NLopt's gradient algorithms
// (L-BFGS, MMA, SLSQP, TNewton) with restarts after line-search failures, or our Newton-CG
// (newton_cg.cpp); the best iterate is kept and reported.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <tuple>

#include "newton_cg.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::design {

using Eigen::VectorXd;
using SpMat = Eigen::SparseMatrix<double>;

namespace {

std::string nlopt_status(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "SUCCESS";
    case nlopt::STOPVAL_REACHED:
      return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED:
      return "FTOL_REACHED";
    case nlopt::XTOL_REACHED:
      return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED:
      return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED:
      return "MAXTIME_REACHED";
    case nlopt::FAILURE:
      return "FAILURE";
    case nlopt::INVALID_ARGS:
      return "INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY:
      return "OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED:
      return "ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP:
      return "FORCED_STOP";
    default:
      return "UNKNOWN";
  }
}

nlopt::algorithm nlopt_algorithm(OptimizationAlgorithm a) {
  switch (a) {
    case OptimizationAlgorithm::Lbfgs:
      return nlopt::LD_LBFGS;
    case OptimizationAlgorithm::Mma:
      return nlopt::LD_MMA;
    case OptimizationAlgorithm::Slsqp:
      return nlopt::LD_SLSQP;
    case OptimizationAlgorithm::TNewton:
      return nlopt::LD_TNEWTON_PRECOND_RESTART;
    case OptimizationAlgorithm::NewtonCg:
      break;  // our own (newton_cg below), not NLopt
  }
  return nlopt::LD_LBFGS;
}

// The stop in words when the convergence rule did not fire (the cap or NLopt's own tolerances).
std::string stop_reason_of_status(const std::string& status, const OptimizationOptions& o) {
  if (status == "MAX_ITERATIONS")
    return str_cat("reached the cap of ", o.max_iterations,
                   " accepted iterations (max_iterations) before converging");
  if (status == "MAXEVAL_REACHED") return "reached the cap on objective evaluations (max_evaluations)";
  if (status == "FTOL_REACHED") return "the last step changed J by less than the relative tolerance (ftol)";
  if (status == "XTOL_REACHED")
    return "the last step changed the heights by less than the relative tolerance (xtol)";
  if (status == "GRADIENT_TOLERANCE") return "the projected gradient fell below gradient_tolerance";
  return str_cat("the optimiser stopped: ", status);
}

}  // namespace

OptimizationReport run_height_optimization(HeightOptimizer& hopt, const OptimizationOptions& options) {
  return run_height_optimization(hopt, options, hopt.initial_parameters());
}

OptimizationReport run_height_optimization(HeightOptimizer& hopt, const OptimizationOptions& options,
                                           const VectorXd& start) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  OptimizationReport rep;
  const int nv = hopt.num_variables();
  UMBRELLA_REQUIRE(start.size() == nv, "optimize: expected ", nv, " starting heights, got ", start.size());
  const VectorXd lower = hopt.lower_bounds();
  VectorXd p = start;
  const int newton0 = hopt.newton_iterations();
  const int failed0 = hopt.profile().failed_solves, step_rejections0 = hopt.profile().step_limit_rejections;

  std::string why;
  rep.before = hopt.evaluate(p, &why);
  if (!std::isfinite(rep.before.total)) throw SolverError("optimize: the initial equilibrium failed: " + why);
  hopt.remember_best();
  VectorXd g = hopt.gradient();
  rep.gradient_norm_before = g.norm();
  VectorXd best_p = p;
  double best_J = rep.before.total;
  // With a fit-power stage, the least-squares stages before it stop once their best max deviation
  // is flat over a short window while J falls by less than 10 % in it (a lead-in cut off while J
  // still fell 27 % in 5 iterations left the 5-edge dome 0.233 % from rest instead of 0.198 %), and
  // the fit-power stage by its best max deviation alone (OptimizationOptions::lead_in_window,
  // fit_power_window).
  const bool power = options.fit_power != 2.0;
  auto short_rule = [&](int window, double objective_change) {
    ConvergenceRule r = options.convergence;
    if (!power || window <= 0) return r;
    r.window = window;
    r.objective_change = objective_change;
    return r;
  };
  const ConvergenceRule lead_in_rule = short_rule(options.lead_in_window, 0.1);
  // J would have to halve within the window to keep the fit-power stage going.
  const ConvergenceRule fit_power_rule = short_rule(options.fit_power_window, 1.0);
  ConvergenceMonitor monitor(lead_in_rule);
  {
    IterationRecord rec{0,
                        1,
                        rep.before,
                        rep.gradient_norm_before,
                        projected_gradient_norm(g, p, lower),
                        hopt.deviation().max_rel};
    rep.history.push_back(rec);
    if (options.on_iteration) options.on_iteration(rec);
    monitor.add(rec.terms.total, rec.deviation_max_rel, rec.projected_gradient_norm);
  }

  // Leave the optimizer at the best equilibrium (warm start from it: zero or one Newton step) and
  // complete the report.
  auto finish = [&]() {
    hopt.restore_best();
    rep.after = hopt.evaluate(best_p, &why);
    if (!std::isfinite(rep.after.total))
      throw SolverError("optimize: re-solving the best heights failed: " + why);
    rep.gradient_norm_after = hopt.gradient().norm();
    rep.deviation_after = hopt.deviation();
    std::tie(rep.top_mm, rep.bottom_mm) = hopt.heights_mm(best_p);
    rep.newton_iterations = hopt.newton_iterations() - newton0;
    rep.failed_equilibria = hopt.profile().failed_solves - failed0;
    rep.step_limit_rejections = hopt.profile().step_limit_rejections - step_rejections0;
    if (rep.stop_reason.empty()) rep.stop_reason = stop_reason_of_status(rep.status, options);
    rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  // The stages, each converging on its own from the previous stage's best, in order:
  // - the first, at the optimizer's attraction;
  // - one per further attraction weight (method-notes §3.6: the best equilibrium re-solved in the
  //   new scene);
  // - the fit-power stage: the same equilibrium, J in the minimax form, not comparable with the
  //   earlier stages', so the best point is re-based on it;
  // - with coarse_tolerance, whose looser |g| every stage before it solves its equilibria to, the
  //   polish at the full tolerance (at most polish_iterations): the cheap model first, the full
  //   one last. A fit-power stage is that last stage itself: it runs at the full tolerance, and
  //   no polish follows (on the dome: 0.1965 % from rest in 1.7 deployments, against 0.191-0.193 %
  //   in 1.9-2.1 with a coarse fit-power stage and a polish).
  enum class StageKind { First, Polish, Attraction, FitPower };
  struct Stage {
    StageKind kind;
    double attraction = 0;
    int max_iterations = 0;
  };
  std::vector<Stage> plan{{StageKind::First, 0, options.max_iterations}};
  const bool coarse = options.coarse_tolerance > 0;
  for (double w : options.attraction_schedule)
    plan.push_back({StageKind::Attraction, w, options.max_iterations});
  if (power) plan.push_back({StageKind::FitPower, 0, options.max_iterations});
  // The fit-power stage decides the result, so with coarse_tolerance it runs at the full tolerance
  // and takes the polish's place.
  if (coarse && !power) plan.push_back({StageKind::Polish, 0, options.polish_iterations});
  const bool has_final = plan.back().kind == StageKind::FitPower || plan.back().kind == StageKind::Polish;
  if (options.stages == OptimizationStages::LeadIn && has_final) plan.pop_back();
  if (options.stages == OptimizationStages::Final) plan.erase(plan.begin(), plan.end() - 1);
  const double full_tolerance = hopt.equilibrium_tolerance();
  auto stage_mark = [&]() {
    StageSummary s;
    s.iterations = rep.iterations;
    s.newton_iterations = hopt.newton_iterations();
    s.equilibrium_solves = hopt.equilibrium_solves();
    s.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  };
  StageSummary mark = stage_mark();
  // Where the running stage started (a leading first stage: the run's start).
  mark.start = rep.before;
  mark.start_deviation_max_rel = rep.history.front().deviation_max_rel;
  // Closes the stage that ran since `mark` (its cost and where it left the design).
  auto close_stage = [&](const Stage& st) {
    const StageSummary now = stage_mark();
    StageSummary s;
    s.name = st.kind == StageKind::First      ? "first"
             : st.kind == StageKind::Polish   ? "polish"
             : st.kind == StageKind::FitPower ? "fit_power"
                                              : "attraction";
    s.attraction = st.kind == StageKind::Attraction ? st.attraction : hopt.simulation_attraction();
    s.equilibrium_tolerance = hopt.equilibrium_tolerance();
    s.edges_per_segment = hopt.model().options().edges_per_segment;
    s.first_iteration = mark.iterations;
    s.start = mark.start;
    s.start_deviation_max_rel = mark.start_deviation_max_rel;
    s.iterations = now.iterations - mark.iterations;
    s.newton_iterations = now.newton_iterations - mark.newton_iterations;
    s.equilibrium_solves = now.equilibrium_solves - mark.equilibrium_solves;
    s.time_s = now.time_s - mark.time_s;
    s.best_total = best_J;
    s.deviation_max_rel = rep.history.empty() ? 0 : rep.history.back().deviation_max_rel;
    s.status = rep.status;
    s.stop_reason = rep.stop_reason.empty() ? stop_reason_of_status(rep.status, options) : rep.stop_reason;
    if (st.kind == StageKind::Polish && rep.status == "MAX_ITERATIONS") {
      // The polish's cap is its designed end: the run's status is the coarse stage's (a polish
      // alone, OptimizationStages::Final, has none before it).
      s.stop_reason = str_cat("polished for ", st.max_iterations,
                              " iterations at the full equilibrium tolerance (polish_iterations)");
      if (!rep.stages.empty()) {
        const StageSummary& before = rep.stages.back();  // the last coarse stage
        if (before.status == "CONVERGED") rep.status = before.status;
        rep.stop_reason = str_cat(before.stop_reason, "; then ", s.stop_reason);
      }
    }
    rep.stages.push_back(s);
    mark = now;
  };
  if (coarse) hopt.set_equilibrium_tolerance(options.coarse_tolerance);
  auto enter_stage = [&](std::size_t stage) {
    hopt.restore_best();
    const Stage& st = plan[stage];
    const bool power_stage = st.kind == StageKind::FitPower;
    if (st.kind == StageKind::Polish) {
      hopt.set_equilibrium_tolerance(full_tolerance);  // re-solves the best equilibrium to it
    } else if (power_stage) {
      hopt.set_fit_power(options.fit_power, options.fit_power_weight);
      hopt.set_equilibrium_tolerance(full_tolerance);
    } else
      hopt.set_simulation_attraction(st.attraction);
    const ObjectiveTerms t = hopt.evaluate(best_p, &why);
    if (!std::isfinite(t.total)) throw SolverError("optimize: the next optimisation stage failed: " + why);
    hopt.remember_best();
    best_J = t.total;
    g = hopt.gradient();
    const double deviation = hopt.deviation().max_rel;
    mark.start = t;
    mark.start_deviation_max_rel = deviation;
    if (power_stage) {
      spdlog::info("optimize: fit power {:g} (weight {:g}): J {:.6e}, deviation max {:.4f} %",
                   options.fit_power, options.fit_power_weight, t.total, 100 * deviation);
    } else if (st.kind == StageKind::Polish) {
      spdlog::info("optimize: polish at |g| < {:g} (at most {} iterations): J {:.6e}, deviation max {:.4f} %",
                   full_tolerance, st.max_iterations, t.total, 100 * deviation);
    } else {
      spdlog::info("optimize: attraction {:g}: J {:.6e}, deviation max {:.4f} %",
                   hopt.simulation_attraction(), t.total, 100 * deviation);
    }
    monitor = ConvergenceMonitor(st.kind == StageKind::Attraction ? lead_in_rule
                                 : power_stage                    ? fit_power_rule
                                                                  : options.convergence);
    monitor.add(t.total, deviation, std::numeric_limits<double>::quiet_NaN());
  };
  // The fit-power stage's accepted iterate with the lowest max deviation (its J is only the means
  // to that): heights, equilibrium and iteration, the stage's start included; at the stage's end
  // the optimiser returns to it. Measured on the dome: with 10 more iterations the minimax J fell
  // 3 % further while the max deviation rose from 0.200 to 0.217 %; the design a builder wants is
  // the closest one.
  struct Closest {
    double deviation = std::numeric_limits<double>::infinity();
    VectorXd p;
    simulate::ModelState state;
    int iteration = -1;
    // Keeps the optimiser's current (accepted) equilibrium at heights p_now when it is closer.
    void note(const HeightOptimizer& h, const VectorXd& p_now, double dev, int it) {
      if (dev >= deviation) return;
      deviation = dev;
      p = p_now;
      state = h.model().state();
      iteration = it;
    }
  };
  auto closest_at_start = [&]() {
    Closest c;
    c.note(hopt, best_p, hopt.deviation().max_rel, rep.iterations);
    return c;
  };
  // Every stage but a leading first one starts by entering it (a new scene or objective).
  auto enters = [&](std::size_t stage) { return stage > 0 || plan.front().kind != StageKind::First; };
  auto return_to_closest = [&](const Closest& c) {
    if (c.iteration < 0 || c.iteration == rep.iterations) return;  // the last iterate is the closest
    hopt.set_tracked_state(c.p, c.state);
    const ObjectiveTerms t = hopt.evaluate(c.p, &why);
    if (!std::isfinite(t.total))
      throw SolverError("optimize: re-solving the fit-power stage's closest heights failed: " + why);
    hopt.remember_best();
    best_p = c.p;
    best_J = t.total;
    rep.stop_reason += str_cat("; the result is iteration ", c.iteration,
                               "'s heights, the stage's lowest max deviation (", 100 * c.deviation, " %)");
  };
  if (options.algorithm == OptimizationAlgorithm::NewtonCg) {
    // The schedule applies to Newton-CG as to NLopt's methods (it was silently ignored before:
    // measured on the reference saddle, the result stayed at the first attraction, 1e-3, and its
    // released state was 4.76 % where the tracked one read 2.28 %).
    for (std::size_t stage = 0; stage < plan.size(); ++stage) {
      if (enters(stage)) enter_stage(stage);
      rep.stop_reason.clear();
      OptimizationOptions staged = options;
      staged.max_iterations = rep.iterations + plan[stage].max_iterations;  // budgets apply per stage
      const bool power_stage = plan[stage].kind == StageKind::FitPower;
      Closest closest = power_stage ? closest_at_start() : Closest{};
      if (power_stage)
        staged.on_iteration = [&](const IterationRecord& r) {
          closest.note(hopt, hopt.parameters(), r.deviation_max_rel, r.iteration);
          if (options.on_iteration) options.on_iteration(r);
        };
      double J = best_J;
      run_newton_cg(hopt, staged, rep, best_p, J, g, monitor);
      best_J = J;
      if (power_stage) return_to_closest(closest);
      close_stage(plan[stage]);
    }
    return finish();
  }
  const int max_evaluations =
      options.max_evaluations > 0 ? options.max_evaluations : 5 * options.max_iterations;
  const double upper = 10 * p.maxCoeff();
  bool hit_max_iterations = false;
  struct Ctx {
    HeightOptimizer* h;
    nlopt::opt* o;
    const OptimizationOptions* options;
    OptimizationReport* rep;
    VectorXd* best_p;
    double* best_J;
    bool* hit_max;
    ConvergenceMonitor* monitor;
    const VectorXd* lower;
    int evaluations = 1;
    int stage_iterations0 = 0;  // budgets apply per stage
    int stage_max_iterations = 0;
    Closest* closest = nullptr;  // the fit-power stage's closest iterate (nullptr: other stages)
  } ctx{&hopt, nullptr, &options, &rep, &best_p, &best_J, &hit_max_iterations, &monitor, &lower};
  auto objective = [](const std::vector<double>& xv, std::vector<double>& grad, void* data) -> double {
    auto& c = *static_cast<Ctx*>(data);
    const VectorXd x = Eigen::Map<const VectorXd>(xv.data(), static_cast<int>(xv.size()));
    ++c.evaluations;
    std::string reason;
    const ObjectiveTerms t = c.h->evaluate(x, &reason);
    if (!std::isfinite(t.total)) {
      // Rejected (evaluate() logged why): +∞ makes NLopt's line search back off; never accepted
      // as an iterate.
      ++c.rep->rejected_evaluations;
      c.rep->rejection_reasons.push_back(reason);
      std::fill(grad.begin(), grad.end(), 0.0);
      return HUGE_VAL;
    }
    double gnorm = 0, pgnorm = std::numeric_limits<double>::quiet_NaN();
    if (!grad.empty()) {
      const VectorXd gp = c.h->gradient();
      std::copy(gp.data(), gp.data() + gp.size(), grad.begin());
      gnorm = gp.norm();
      pgnorm = projected_gradient_norm(gp, x, *c.lower);
    }
    if (t.total < *c.best_J) {
      *c.best_J = t.total;
      *c.best_p = x;
      c.h->remember_best();
      ++c.rep->iterations;
      IterationRecord rec{c.rep->iterations, c.evaluations, t, gnorm, pgnorm, c.h->deviation().max_rel};
      c.rep->history.push_back(rec);
      if (c.closest) c.closest->note(*c.h, x, rec.deviation_max_rel, rec.iteration);
      if (c.options->on_iteration) c.options->on_iteration(rec);
      c.rep->stop_reason = c.monitor->add(t.total, rec.deviation_max_rel, pgnorm);
      if (!c.rep->stop_reason.empty()) {
        c.o->force_stop();
      } else if (c.rep->iterations - c.stage_iterations0 >= c.stage_max_iterations) {
        *c.hit_max = true;
        c.o->force_stop();
      }
    }
    return t.total;
  };
  // NLopt's L-BFGS ends with FAILURE when a line search cannot decrease J (a gradient that is
  // off where the equilibrium is soft, as on saddles). After progress, restart it from the best
  // point with a fresh memory, at most max_restarts times, within the same budgets.
  for (std::size_t stage = 0; stage < plan.size(); ++stage) {
    hit_max_iterations = false;
    rep.stop_reason.clear();
    ctx.stage_iterations0 = rep.iterations;
    ctx.stage_max_iterations = plan[stage].max_iterations;
    const int stage_evaluations0 = ctx.evaluations;
    if (enters(stage)) enter_stage(stage);
    Closest closest;
    if (plan[stage].kind == StageKind::FitPower) {
      closest = closest_at_start();
      ctx.closest = &closest;
    }
    for (int run = 0;; ++run) {
      const int iterations_before = rep.iterations;
      const double best_before = best_J;
      nlopt::opt o(nlopt_algorithm(options.algorithm), static_cast<unsigned>(nv));
      o.set_lower_bounds(std::vector<double>(lower.data(), lower.data() + nv));
      // No upper bound in the authors' problem; MMA/SLSQP need a finite box, so 10× the largest start.
      o.set_upper_bounds(std::vector<double>(nv, upper));
      o.set_ftol_rel(options.relative_objective_tolerance);
      o.set_xtol_rel(options.relative_parameter_tolerance);
      o.set_maxeval(std::max(1, max_evaluations - (ctx.evaluations - stage_evaluations0)));
      ctx.o = &o;
      o.set_min_objective(objective, &ctx);
      hopt.restore_best();
      std::vector<double> xv(best_p.data(), best_p.data() + nv);
      double fmin = 0;
      try {
        const nlopt::result r = o.optimize(xv, fmin);
        rep.status = nlopt_status(r);
        rep.success = r > 0;
      } catch (const nlopt::forced_stop&) {
        const bool converged = !rep.stop_reason.empty();
        rep.status = converged ? "CONVERGED" : hit_max_iterations ? "MAX_ITERATIONS" : "FORCED_STOP";
        rep.success = converged || hit_max_iterations;  // our own stopping rules on accepted iterations
      } catch (const nlopt::roundoff_limited&) {
        rep.status = "ROUNDOFF_LIMITED";  // a failure code of NLopt, reported as such
        rep.success = false;
      } catch (const std::invalid_argument& e) {
        rep.status = std::string("INVALID_ARGS: ") + e.what();
      } catch (const std::bad_alloc&) {
        rep.status = "OUT_OF_MEMORY";
      } catch (const std::runtime_error& e) {
        rep.status = std::string("FAILURE: ") + e.what();
      }
      const bool line_search_failure =
          rep.status == "ROUNDOFF_LIMITED" || rep.status.rfind("FAILURE", 0) == 0;
      const bool progressed = rep.iterations > iterations_before && best_J < best_before;
      if (!line_search_failure || !progressed || run >= options.max_restarts ||
          ctx.evaluations - stage_evaluations0 >= max_evaluations)
        break;
      ++rep.restarts;
      spdlog::info("optimize: NLopt stopped with {} after {} iterations; restart {} from the best point",
                   rep.status, rep.iterations, rep.restarts);
    }
    if (ctx.closest) return_to_closest(closest);
    ctx.closest = nullptr;
    close_stage(plan[stage]);
  }
  rep.evaluations = ctx.evaluations;

  return finish();
}

}  // namespace umbrella::design
