#include "engine/core/file_io.h"

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace fs = std::filesystem;

TEST(FileIo, AtomicWriteRoundTrips) {
  test::ScratchDir dir;
  write_text_file_atomic(dir / "sub/a.txt", "hello");
  EXPECT_EQ(read_text_file(dir / "sub/a.txt"), "hello");
  write_text_file_atomic(dir / "sub/a.txt", "again");
  EXPECT_EQ(read_text_file(dir / "sub/a.txt"), "again");
  // Nothing but the destination is left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "sub"), fs::directory_iterator()), 1);
}

TEST(FileIo, UncommittedOutputLeavesNothing) {
  test::ScratchDir dir;
  try {
    AtomicOutput out(dir / "half.exr");
    write_text_file_atomic(out.temp_path(), "partial");
    throw bad_input("writer failed halfway");
  } catch (const Error&) {
  }
  EXPECT_FALSE(fs::exists(dir / "half.exr"));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(FileIo, MissingFileIsBadInput) {
  try {
    read_file("/nonexistent/rayfold/file");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_EQ(*e.file(), "/nonexistent/rayfold/file");
  }
}

}  // namespace rayfold
