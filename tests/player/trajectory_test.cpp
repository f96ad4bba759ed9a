// Trajectories through parameter space: the diagonal, trajectory files and their errors, the
// nearest sample and the blend weights.

#include <gtest/gtest.h>

#include <fstream>
#include <numeric>

#include "player/trajectory.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_paths.h"

namespace rayfold::player {
namespace {

const std::vector<uint32_t> kSamples = {8, 4};

TEST(Trajectory, DiagonalRunsFromTheFirstSampleToTheLast) {
  const auto points = diagonal_trajectory(kSamples, 8);
  ASSERT_EQ(points.size(), 8u);
  EXPECT_EQ(points.front(), (ParameterPoint{0, 0}));
  EXPECT_EQ(points.back(), (ParameterPoint{7, 3}));
  // Every frame a new sample of the longest dimension.
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(nearest_sample(points[i], kSamples)[0], i);
  EXPECT_DOUBLE_EQ(points[4][1], 3.0 * 4 / 7);
  EXPECT_EQ(diagonal_trajectory(kSamples, 1).front(), (ParameterPoint{0, 0}));
}

TEST(Trajectory, NearestSampleRoundsHalvesUpAndClamps) {
  EXPECT_EQ(nearest_sample({2.5, 0.49}, kSamples), (std::vector<uint32_t>{3, 0}));
  EXPECT_EQ(nearest_sample({7.0, 3.0}, kSamples), (std::vector<uint32_t>{7, 3}));
}

TEST(Trajectory, BlendWeightsAreMultilinearAndSumToOne) {
  const auto around = blend_samples({2.25, 1.5}, kSamples);
  ASSERT_EQ(around.size(), 4u);
  double total = 0;
  for (const auto& s : around) {
    total += s.weight;
    const double wx = s.index[0] == 2 ? 0.75 : 0.25, wy = 0.5;
    EXPECT_DOUBLE_EQ(s.weight, wx * wy);
  }
  EXPECT_DOUBLE_EQ(total, 1.0);
  // On a sample only that sample; at the last sample no neighbour past it.
  EXPECT_EQ(blend_samples({3, 1}, kSamples).size(), 1u);
  const auto last = blend_samples({7, 3}, kSamples);
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].index, (std::vector<uint32_t>{7, 3}));
  EXPECT_DOUBLE_EQ(last[0].weight, 1.0);
}

TEST(Trajectory, FilesAreReadAndResampled) {
  test::ScratchDir dir;
  std::ofstream(dir / "path.txt") << "# view light\n0 0\n7, 3  # the far corner\n\n";
  const auto points = load_trajectory(dir / "path.txt", kSamples, 0);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1], (ParameterPoint{7, 3}));
  const auto resampled = load_trajectory(dir / "path.txt", kSamples, 3);
  ASSERT_EQ(resampled.size(), 3u);
  EXPECT_NEAR(resampled[1][0], 3.5, 1e-12);
  EXPECT_NEAR(resampled[1][1], 1.5, 1e-12);
}

TEST(Trajectory, BadFilesNameTheFileAndLine) {
  test::ScratchDir dir;
  auto message = [&](const std::string& text) {
    std::ofstream(dir / "bad.txt", std::ios::trunc) << text;
    return std::string(test::expect_error([&] { load_trajectory(dir / "bad.txt", kSamples, 0); }).what());
  };
  EXPECT_NE(message("0 0\n1 x\n").find("line 2: '1 x' is not a list of numbers"), std::string::npos);
  EXPECT_NE(message("0 0 0\n").find("3 values"), std::string::npos);
  EXPECT_NE(message("8 0\n").find("outside"), std::string::npos);
  EXPECT_NE(message("# nothing\n").find("no point"), std::string::npos);
  EXPECT_NE(message("nan 0\n").find("bad.txt"), std::string::npos);
  EXPECT_NE(std::string(test::expect_error([&] { load_trajectory(dir / "missing.txt", kSamples, 0); }).what())
                .find("missing.txt"),
            std::string::npos);
}

}  // namespace
}  // namespace rayfold::player
