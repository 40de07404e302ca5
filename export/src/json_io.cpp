#include "umbrella/io/json_io.hpp"

#include <cmath>
#include <iostream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/core/json_text.hpp"

namespace umbrella::io {

std::string find_non_finite(const nlohmann::json& j) {
  if (j.is_number_float()) return std::isfinite(j.get<double>()) ? "" : "<value>";
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string sub = find_non_finite(it.value());
      if (!sub.empty()) return sub == "<value>" ? it.key() : it.key() + "." + sub;
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string sub = find_non_finite(j[i]);
      if (!sub.empty()) return str_cat("[", i, "]", sub == "<value>" ? "" : "." + sub);
    }
  }
  return "";
}

void write_json(const std::string& path, const nlohmann::json& j, int indent) {
  const std::string bad = find_non_finite(j);
  if (!bad.empty())
    throw InvalidInput(str_cat("refusing to write ", path, ": ", bad, " is not a finite number"));
  const std::string text = j.dump(indent);
  if (path == "-") {  // the data a command was asked to print: stdout (messages are on stderr)
    std::cout << text << '\n' << std::flush;
    return;
  }
  core::write_file_atomically(path, [&](std::ostream& os) { os << text << '\n'; });
}

nlohmann::json read_json(const std::string& path) {
  return core::read_json_file(path);
}

}  // namespace umbrella::io
