#pragma once
// Writes gzip files the way Python's gzip module does, for tests of the readers (link ZLIB::ZLIB).
#include <zlib.h>

#include <stdexcept>
#include <string>

namespace umbrella::test {

inline void write_gzip(const std::string& path, const std::string& bytes) {
  gzFile f = gzopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("gzopen failed: " + path);
  const int n = gzwrite(f, bytes.data(), static_cast<unsigned>(bytes.size()));
  gzclose(f);
  if (n != static_cast<int>(bytes.size())) throw std::runtime_error("gzwrite failed: " + path);
}

}  // namespace umbrella::test
