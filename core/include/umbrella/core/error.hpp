#pragma once
// One error policy for the whole project (style.md §9). Library code throws these; the CLI maps
// them to exit codes: InvalidInput -> 2, IoError -> 2, SolverError -> 3, everything else -> 4.
#include <sstream>
#include <stdexcept>
#include <string>

namespace umbrella {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// The user's input (file content, parameter) is wrong; the message names the culprit.
class InvalidInput : public Error {
 public:
  using Error::Error;
};
/// A file could not be read or written.
class IoError : public Error {
 public:
  using Error::Error;
};
/// Geometry that cannot be processed (degenerate, non-manifold, ...).
class GeometryError : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};
/// A numerical solver failed; the message says why and where.
class SolverError : public Error {
 public:
  using Error::Error;
};

namespace detail {
inline void append_all(std::ostringstream&) {}
template <typename T, typename... Rest>
void append_all(std::ostringstream& os, const T& v, const Rest&... rest) {
  os << v;
  append_all(os, rest...);
}
}  // namespace detail

/// Concatenates the arguments with operator<< into one message.
template <typename... Args>
std::string str_cat(const Args&... args) {
  std::ostringstream os;
  detail::append_all(os, args...);
  return os.str();
}

}  // namespace umbrella

/// Always-on check of user input: throws ExceptionType with the streamed message.
#define UMBRELLA_REQUIRE_AS(ExceptionType, cond, ...)                   \
  do {                                                                  \
    if (!(cond)) throw ExceptionType(::umbrella::str_cat(__VA_ARGS__)); \
  } while (0)
#define UMBRELLA_REQUIRE(cond, ...) UMBRELLA_REQUIRE_AS(::umbrella::InvalidInput, cond, __VA_ARGS__)

#ifndef NDEBUG
#define UMBRELLA_ASSERT(cond)                                                               \
  do {                                                                                      \
    if (!(cond))                                                                            \
      throw ::umbrella::Error(                                                              \
          ::umbrella::str_cat("internal error: ", #cond, " at ", __FILE__, ":", __LINE__)); \
  } while (0)
#else
#define UMBRELLA_ASSERT(cond) ((void)0)
#endif
