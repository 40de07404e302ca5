#pragma once
// CSV tables (RFC 4180 quoting), written atomically. A first comment-free header row names the
// columns; units go into the column names ("length_mm").
#include <string>
#include <vector>

namespace umbrella::io {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  /// Adds a row; throws InvalidInput when its size differs from the header.
  void add(std::vector<std::string> row);
};

/// Formats a number with `digits` decimals (no exponent), for CSV cells.
std::string csv_number(double v, int digits = 3);
void write_csv(const std::string& path, const CsvTable& table);
/// Reads a CSV written by write_csv (quoted fields supported). Throws IoError.
CsvTable read_csv(const std::string& path);

}  // namespace umbrella::io
