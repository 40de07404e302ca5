// The Python module `umbrella_fab`: the libraries behind the CLI as calls on NumPy arrays and
// dicts (issue 24). Nothing of the physics is here: every function calls the module functions the
// subcommands call, with the same options (flag names without the dashes) and the same messages.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "convert.hpp"
#include "umbrella/core/error.hpp"

namespace umbrella::python {
namespace {

// Library messages go to stderr as the CLI's do ([info] ..., [warning] ...); a notebook sees
// warnings and errors unless told otherwise.
void set_up_logging() {
  auto logger = spdlog::get("umbrella_fab");
  if (!logger) logger = spdlog::stderr_logger_mt("umbrella_fab");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%l] %v");
  spdlog::set_level(spdlog::level::warn);
}

}  // namespace

PYBIND11_MODULE(umbrella_fab, m) {
  m.doc() =
      "umbrella-fab from Python: Design, deploy, optimize, analyze, export, layout, validate. Lengths in mm; "
      "bad input raises ValueError (OSError for files that cannot be read or written), a solver that does "
      "not "
      "converge raises SolverError with its report.";
  m.attr("__version__") = UMBRELLA_VERSION;
  set_up_logging();
  m.def(
      "set_log_level",
      [](const std::string& level) {
        const auto l = spdlog::level::from_str(level);
        UMBRELLA_REQUIRE(l != spdlog::level::off || level == "off", "--log-level: \"", level,
                         "\" is not trace, debug, info, warn, error or off");
        spdlog::set_level(l);
      },
      py::arg("level"), "Library messages on stderr: trace, debug, info, warn (default), error or off.");
  // The solver's threads (rod assembly; OMP_NUM_THREADS at start-up, as for the CLI).
  m.def(
      "set_num_threads",
      [](int n) {
        UMBRELLA_REQUIRE(n >= 1, "set_num_threads: ", n, " is not a thread count (>= 1)");
#ifdef _OPENMP
        omp_set_num_threads(n);
#else
        throw Error("set_num_threads: built without OpenMP (the solver uses every core)");
#endif
      },
      py::arg("n"), "Threads of the solver's assembly from now on (OMP_NUM_THREADS sets it at start-up).");
  m.def("num_threads", [] {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 0;
#endif
  });
  register_errors(m);
  bind_design(m);
  bind_deploy(m);
  bind_optimize(m);
  bind_fab(m);
  bind_validate(m);
}

}  // namespace umbrella::python
