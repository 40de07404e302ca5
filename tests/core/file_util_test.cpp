// Atomic writes and gzip-aware reading (core/file_util.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "umbrella/core/error.hpp"
#include "umbrella/core/file_util.hpp"
#include "umbrella_test/gzip.hpp"
#include "umbrella_test/temp_dir.hpp"

namespace umbrella::core {
namespace {
namespace fs = std::filesystem;

template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(AtomicWrite, WritesTheWholeFile) {
  test::TempDir tmp;
  const std::string path = tmp.file("out.txt");
  write_file_atomically(path, [](std::ostream& os) { os << "hello\n"; });
  EXPECT_EQ(test::read_text(path), "hello\n");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"out.txt"});
}

TEST(AtomicWrite, ReplacesAnExistingFile) {
  test::TempDir tmp;
  const std::string path = tmp.file("out.txt");
  test::write_text(path, "old contents");
  write_file_atomically(path, [](std::ostream& os) { os << "new"; });
  EXPECT_EQ(test::read_text(path), "new");
}

TEST(AtomicWrite, ThrowingWriterLeavesOldFileIntact) {
  test::TempDir tmp;
  const std::string path = tmp.file("out.txt");
  test::write_text(path, "old contents");
  EXPECT_THROW(write_file_atomically(path,
                                     [](std::ostream& os) {
                                       os << "half a file";
                                       os.flush();
                                       throw std::runtime_error("writer failed half-way");
                                     }),
               std::runtime_error);
  EXPECT_EQ(test::read_text(path), "old contents");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"out.txt"}) << "temporary file left behind";
}

TEST(AtomicWrite, ThrowingWriterCreatesNoFile) {
  test::TempDir tmp;
  const std::string path = tmp.file("new.txt");
  EXPECT_THROW(write_file_atomically(path, [](std::ostream&) { throw InvalidInput("no"); }), InvalidInput);
  EXPECT_TRUE(tmp.entries().empty());
}

TEST(AtomicWrite, PathWriterThatThrowsLeavesOldFileIntact) {
  test::TempDir tmp;
  const std::string path = tmp.file("mesh.stl");
  test::write_text(path, "old");
  EXPECT_THROW(write_path_atomically(path,
                                     [](const std::string& t) {
                                       test::write_text(t, "partial");
                                       throw IoError("library failed");
                                     }),
               IoError);
  EXPECT_EQ(test::read_text(path), "old");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"mesh.stl"});
}

TEST(AtomicWrite, PathWriterThatCreatesNothingIsAnError) {
  test::TempDir tmp;
  const std::string path = tmp.file("mesh.stl");
  test::write_text(path, "old");
  const std::string msg = message_of([&] { write_path_atomically(path, [](const std::string&) {}); });
  EXPECT_NE(msg.find("produced no file"), std::string::npos) << msg;
  EXPECT_EQ(test::read_text(path), "old");
}

TEST(AtomicWrite, PathWriterResultIsRenamedIntoPlace) {
  test::TempDir tmp;
  const std::string path = tmp.file("mesh.stl");
  write_path_atomically(path, [&](const std::string& t) {
    EXPECT_EQ(fs::path(t).parent_path(), tmp.path()) << "temporary must sit beside the destination";
    test::write_text(t, "solid");
  });
  EXPECT_EQ(test::read_text(path), "solid");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"mesh.stl"});
}

TEST(AtomicWrite, CreatesMissingParentFolders) {
  test::TempDir tmp;
  const std::string path = tmp.file("a/b/out.json");
  write_file_atomically(path, [](std::ostream& os) { os << "{}"; });
  EXPECT_EQ(test::read_text(path), "{}");
}

TEST(AtomicWrite, UnwritableFolderIsAnIoError) {
  test::TempDir tmp;
  test::write_text(tmp.file("plain-file"), "x");
  // A path "through" a regular file cannot be created.
  EXPECT_THROW(write_file_atomically(tmp.file("plain-file/out.json"), [](std::ostream& os) { os << "{}"; }),
               IoError);
}

TEST(ReadFile, PlainFileIsReturnedAsIs) {
  test::TempDir tmp;
  const std::string path = tmp.file("plain.json");
  test::write_text(path, "{\"a\": 1}");
  EXPECT_EQ(read_file_maybe_gzip(path), "{\"a\": 1}");
}

TEST(ReadFile, GzipIsInflated) {
  test::TempDir tmp;
  std::string big;
  for (int i = 0; i < 20000; ++i) big += "line " + std::to_string(i) + "\n";  // > one 64 KiB buffer
  test::write_gzip(tmp.file("data.json.gz"), big);
  EXPECT_EQ(read_file_maybe_gzip(tmp.file("data.json.gz")), big);
  // Detection is by content, not by name.
  fs::rename(tmp.file("data.json.gz"), tmp.file("data.json"));
  EXPECT_EQ(read_file_maybe_gzip(tmp.file("data.json")), big);
}

TEST(ReadFile, BundledReferenceIsGzipJson) {
  const std::string text = read_file_maybe_gzip(std::string(UMBRELLA_DATA_DIR) + "/hemisphere_5t.json.gz");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.front(), '{');
  EXPECT_FALSE(is_gzip(text));
}

TEST(ReadFile, GzNameThatIsNotGzipIsAClearError) {
  test::TempDir tmp;
  const std::string path = tmp.file("design.json.gz");
  test::write_text(path, "{\"a\": 1}");
  std::string msg;
  try {
    read_file_maybe_gzip(path);
  } catch (const InvalidInput& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a gzip file"), std::string::npos) << msg;
}

TEST(ReadFile, TruncatedGzipIsAClearError) {
  test::TempDir tmp;
  std::string text;
  for (int i = 0; i < 5000; ++i) text += std::to_string(i * 7919 % 10007) + ",";
  test::write_gzip(tmp.file("full.gz"), text);
  const std::string bytes = test::read_text(tmp.file("full.gz"));
  const std::string path = tmp.file("cut.json.gz");
  test::write_text(path, bytes.substr(0, bytes.size() / 2));
  std::string msg;
  try {
    read_file_maybe_gzip(path);
  } catch (const InvalidInput& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

TEST(ReadFile, GzipCutAnywhereIsReportedAsTruncated) {
  test::TempDir tmp;
  std::string text;
  for (int i = 0; i < 40000; ++i) text += std::to_string(i * 7919 % 10007) + ",";  // several 64 KiB blocks
  test::write_gzip(tmp.file("full.gz"), text);
  const std::string bytes = test::read_text(tmp.file("full.gz"));
  ASSERT_EQ(read_file_maybe_gzip(tmp.file("full.gz")), text);
  // Inside the header, inside the deflate data, and inside the 8-byte trailer (CRC, size).
  for (std::size_t cut : {std::size_t{2}, std::size_t{9}, std::size_t{10}, std::size_t{100}, bytes.size() / 3,
                          bytes.size() - 8, bytes.size() - 4, bytes.size() - 1}) {
    const std::string path = tmp.file("cut.gz");
    test::write_text(path, bytes.substr(0, cut));
    std::string msg;
    try {
      read_file_maybe_gzip(path);
    } catch (const InvalidInput& e) {
      msg = e.what();
    }
    EXPECT_NE(msg.find("truncated gzip file"), std::string::npos) << "cut at " << cut << ": " << msg;
  }
}

TEST(ReadFile, CorruptGzipIsAClearError) {
  test::TempDir tmp;
  test::write_gzip(tmp.file("full.gz"), std::string(10000, 'x') + "some text to compress");
  std::string bytes = test::read_text(tmp.file("full.gz"));
  for (std::size_t i = 12; i < bytes.size() - 8; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  const std::string path = tmp.file("corrupt.gz");
  test::write_text(path, bytes);
  std::string msg;
  try {
    read_file_maybe_gzip(path);
  } catch (const InvalidInput& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("gzip"), std::string::npos) << msg;
}

TEST(ReadFile, MissingFileAndFolderAreIoErrors) {
  test::TempDir tmp;
  const std::string missing = tmp.file("nope.json");
  EXPECT_NE(message_of([&] { read_file_maybe_gzip(missing); }).find("no such file"), std::string::npos);
  EXPECT_THROW(read_file_maybe_gzip(missing), IoError);
  EXPECT_THROW(read_file_maybe_gzip(tmp.path().string()), IoError);
}

TEST(ReadFile, GzipMagicDetection) {
  EXPECT_TRUE(is_gzip(std::string("\x1f\x8b\x08", 3)));
  EXPECT_FALSE(is_gzip("{}"));
  EXPECT_FALSE(is_gzip(std::string("\x1f", 1)));
  EXPECT_FALSE(is_gzip(""));
}

}  // namespace
}  // namespace umbrella::core
