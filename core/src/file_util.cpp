#include "umbrella/core/file_util.hpp"

#include <zlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "umbrella/core/error.hpp"

namespace umbrella::core {
namespace fs = std::filesystem;

namespace {
std::string temporary_path_beside(const std::string& path) {
  // Same folder as the destination so that rename() stays on one file system (atomic).
  std::random_device rd;
  const fs::path p(path);
  const std::string stem = p.filename().string();
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  return (dir / ("." + stem + ".tmp" + std::to_string(rd()))).string();
}

void ensure_parent_exists(const std::string& path) {
  const fs::path p(path);
  if (p.has_parent_path() && !fs::exists(p.parent_path())) {
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
    if (ec) throw IoError(str_cat("cannot create folder ", p.parent_path().string(), ": ", ec.message()));
  }
}
}  // namespace

void write_path_atomically(const std::string& path,
                           const std::function<void(const std::string& tmp_path)>& write) {
  ensure_parent_exists(path);
  const std::string tmp = temporary_path_beside(path);
  try {
    write(tmp);
    if (!fs::exists(tmp)) throw IoError(str_cat("writer produced no file for ", path));
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw IoError(str_cat("cannot write ", path, ": ", ec.message()));
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  write_path_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError(str_cat("cannot open ", path, " for writing"));
    write(out);
    out.flush();
    if (!out) throw IoError(str_cat("error while writing ", path));
  });
}

bool is_gzip(const std::string& bytes) {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
         static_cast<unsigned char>(bytes[1]) == 0x8b;
}

namespace {
std::string gunzip(const std::string& in, const std::string& path) {
  z_stream zs{};
  if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) throw Error("zlib initialisation failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  std::string out;
  char buf[1 << 16];
  int ret = Z_OK;
  do {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof(buf);
    ret = inflate(&zs, Z_NO_FLUSH);
    if (ret == Z_BUF_ERROR && zs.avail_in == 0) break;  // input ended inside the stream: truncated
    if (ret != Z_OK && ret != Z_STREAM_END) {
      inflateEnd(&zs);
      throw InvalidInput(str_cat(path, ": not a valid gzip file (", zs.msg ? zs.msg : "corrupt data", ")"));
    }
    out.append(buf, sizeof(buf) - zs.avail_out);
  } while (ret != Z_STREAM_END && (zs.avail_in > 0 || zs.avail_out == 0));
  inflateEnd(&zs);
  if (ret != Z_STREAM_END) throw InvalidInput(str_cat(path, ": truncated gzip file"));
  return out;
}
}  // namespace

std::string read_file_maybe_gzip(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(str_cat(path, ": no such file"));
  if (fs::is_directory(path, ec)) throw IoError(str_cat(path, ": is a folder, not a file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(str_cat(path, ": cannot open for reading"));
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string bytes = ss.str();
  const bool gz_name = path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  if (is_gzip(bytes)) return gunzip(bytes, path);
  if (gz_name) throw InvalidInput(str_cat(path, ": not a gzip file (name ends in .gz)"));
  return bytes;
}

}  // namespace umbrella::core
