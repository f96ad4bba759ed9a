// gtest's main for every Rayfold test binary: quiet logging unless RAYFOLD_LOG says otherwise.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "engine/core/log.h"

namespace {

// GoogleTest 1.12 marks the tests of a suite whose SetUpTestSuite fails as skipped, and ctest
// counts them as skips; this names the cause on one line (scripts/test.sh fails on such skips).
class SuiteSetUpFailures : public ::testing::EmptyTestEventListener {
  void OnTestSuiteEnd(const ::testing::TestSuite& suite) override {
    if (suite.ad_hoc_test_result().Failed())
      std::fprintf(stderr, "rayfold-test: error: the set-up or tear-down of test suite %s failed\n", suite.name());
  }
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new SuiteSetUpFailures);
  if (!std::getenv("RAYFOLD_LOG")) rayfold::log::set_level(rayfold::log::Level::Warn);
  return RUN_ALL_TESTS();
}
