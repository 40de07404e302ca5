#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella/io/csv.hpp"

namespace umbrella::io {

void CsvTable::add(std::vector<std::string> row) {
  UMBRELLA_REQUIRE(row.size() == header.size(), "CSV row has ", row.size(), " cells, header has ",
                   header.size());
  rows.push_back(std::move(row));
}

std::string csv_number(double v, int digits) {
  UMBRELLA_REQUIRE(std::isfinite(v), "CSV: refusing to write a non-finite number");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

namespace {
std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}
void write_row(std::ostream& os, const std::vector<std::string>& r) {
  for (std::size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << quote(r[i]);
  os << "\n";
}
std::vector<std::string> parse_row(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool inq = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (inq) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        cur += '"', ++i;
      else if (c == '"')
        inq = false;
      else
        cur += c;
    } else if (c == '"')
      inq = true;
    else if (c == ',')
      out.push_back(cur), cur.clear();
    else if (c != '\r')
      cur += c;
  }
  out.push_back(cur);
  return out;
}
}  // namespace

void write_csv(const std::string& path, const CsvTable& t) {
  core::write_file_atomically(path, [&](std::ostream& os) {
    write_row(os, t.header);
    for (const auto& r : t.rows) write_row(os, r);
  });
}

CsvTable read_csv(const std::string& path) {
  std::ifstream in(path);
  UMBRELLA_REQUIRE_AS(IoError, in.good(), "cannot open CSV file ", path);
  CsvTable t;
  std::string line;
  if (std::getline(in, line)) t.header = parse_row(line);
  while (std::getline(in, line))
    if (!line.empty()) t.rows.push_back(parse_row(line));
  return t;
}

}  // namespace umbrella::io
