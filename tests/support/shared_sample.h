#pragma once
// Tests that read the shared samples (../shared/samples, e.g. the Cycles Cornell renders). A
// missing sample skips such a test on a developer's machine but fails it under CI (CI=true) or
// with RAYFOLD_REQUIRE_SAMPLES=1, so that absent data never passes for a green run.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace rayfold::test {

// CI=true (or 1), or RAYFOLD_REQUIRE_SAMPLES=1.
bool samples_required();

// The one line a skipped or failed test gives for a missing sample.
std::string missing_sample_message(const std::filesystem::path& path);

// The Blender Cycles renders of the Cornell scene (samples/cycles-cornell/README.md), and their
// parameter space written into `dir` (the glTF by absolute path): orbit × lift, 4 × 2 samples,
// 160×120, 64 samples per pixel like the renders.
std::filesystem::path cornell_dir();
std::filesystem::path write_cornell_space(const std::filesystem::path& dir);

}  // namespace rayfold::test

// Ends the test (or fixture SetUp) when `file` does not exist: a failure when samples are
// required, a skip otherwise.
#define RAYFOLD_NEED_SHARED_SAMPLE(file)                                                  \
  do {                                                                                    \
    const ::std::filesystem::path rayfold_sample_path_((file));                           \
    if (!::std::filesystem::exists(rayfold_sample_path_)) {                               \
      if (::rayfold::test::samples_required())                                            \
        FAIL() << ::rayfold::test::missing_sample_message(rayfold_sample_path_);          \
      else GTEST_SKIP() << ::rayfold::test::missing_sample_message(rayfold_sample_path_); \
    }                                                                                     \
  } while (0)
