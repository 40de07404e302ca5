#include "umbrella/io/json_io.hpp"

#include <cmath>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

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
  core::write_file_atomically(path, [&](std::ostream& os) { os << text << '\n'; });
}

nlohmann::json read_json(const std::string& path) {
  const std::string bytes = core::read_file_maybe_gzip(path);
  try {
    return nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidInput(str_cat(path, ": not valid JSON (", e.what(), ")"));
  }
}

}  // namespace umbrella::io
