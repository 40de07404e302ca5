#pragma once
// File helpers every writer uses: atomic writes (temporary file in the destination folder, then
// rename, so a failed run never leaves a half-written file where a good one was) and reading of
// plain or gzip-compressed files.
#include <functional>
#include <ostream>
#include <string>

namespace umbrella::core {

/// Calls `write` on a stream to a temporary file beside `path`, then renames it over `path`.
/// On any exception the temporary is removed and `path` is untouched. Throws IoError.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);
/// Same, for writers that need a file name (third-party libraries): `write(tmp_path)` must
/// create tmp_path; it is renamed to `path` when `write` returns normally.
void write_path_atomically(const std::string& path,
                           const std::function<void(const std::string& tmp_path)>& write);

/// Reads a whole file; transparently inflates gzip (magic 1f 8b). Throws IoError / InvalidInput.
std::string read_file_maybe_gzip(const std::string& path);
/// True when the bytes start with the gzip magic.
bool is_gzip(const std::string& bytes);

}  // namespace umbrella::core
