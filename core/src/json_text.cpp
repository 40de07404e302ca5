#include "umbrella/core/json_text.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"

namespace umbrella::core {
using json = nlohmann::json;

namespace {

// A SAX consumer that builds nothing and only knows where it is: the key or index of every open
// object and array. It runs only after a plain parse failed on a number overflow, so the normal
// path pays nothing for it; when the parser reports the error, the path is that of the field
// whose value did not fit.
class FieldTracker {
 public:
  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(json::number_integer_t) { return value(); }
  bool number_unsigned(json::number_unsigned_t) { return value(); }
  bool number_float(json::number_float_t, const json::string_t&) { return value(); }
  bool string(json::string_t&) { return value(); }
  bool binary(json::binary_t&) { return value(); }
  bool start_object(std::size_t) {
    levels_.push_back({true, "", 0});
    return true;
  }
  bool key(json::string_t& k) {
    levels_.back().key = k;
    return true;
  }
  bool end_object() { return close(); }
  bool start_array(std::size_t) {
    levels_.push_back({false, "", 0});
    return true;
  }
  bool end_array() { return close(); }
  bool parse_error(std::size_t position, const std::string& token, const nlohmann::detail::exception&) {
    failed_ = true;
    position_ = position;
    token_ = token;
    for (const auto& l : levels_)
      path_ += l.object ? (path_.empty() ? "" : ".") + l.key : str_cat("[", l.index, "]");
    return false;
  }

  bool failed() const { return failed_; }
  const std::string& path() const { return path_; }
  const std::string& token() const { return token_; }
  std::size_t position() const { return position_; }

 private:
  struct Level {
    bool object;
    std::string key;
    std::size_t index;  ///< arrays: elements completed so far = index of the one being read
  };
  bool value() {
    if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
    return true;
  }
  bool close() {
    levels_.pop_back();
    return value();
  }
  std::vector<Level> levels_;
  bool failed_ = false;
  std::string path_, token_;
  std::size_t position_ = 0;
};

// 1-based line and column of byte `offset` of the text.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < std::min(offset, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::out_of_range& e) {
    if (e.id != 406) throw;
    FieldTracker where;
    json::sax_parse(text, &where);
    if (!where.failed()) throw;  // cannot happen: the same text, the same parser
    // The parser reports the position after the number: its first byte is the token's length back.
    const std::size_t start = where.position() - std::min(where.position(), where.token().size());
    const auto [line, column] = line_column(text, start);
    throw InvalidInput(str_cat(file, ": ", where.path().empty() ? "the document" : where.path(),
                               ": the number ", where.token(), " is out of the range of a double (line ",
                               line, ", column ", column, ")"));
  }
}

json read_json_file(const std::string& path) {
  const std::string bytes = read_file_maybe_gzip(path);
  try {
    return parse_json_text(bytes, path);
  } catch (const json::parse_error& e) {
    throw InvalidInput(str_cat(path, ": not valid JSON (", e.what(), ")"));
  }
}

}  // namespace umbrella::core
