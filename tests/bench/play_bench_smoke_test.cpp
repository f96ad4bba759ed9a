// The playback benchmark's smoke run on the tiny test pack: its table and JSON carry every figure.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_content.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(PlayBench, SmokeRunWritesTheFigures) {
  std::string error;
  const test::TestContent content = test::test_content(&error);
  ASSERT_FALSE(content.pack.empty()) << error;
  test::ScratchDir dir;
  const std::string command = test::program("rayfold-bench-play").string() + " --pack tiny=" + content.pack.string() +
                              " --size 96x72 --runs 1 --out " + dir.path().string();
  std::string output;
  ASSERT_EQ(test::run_command(command, &output), 0) << output;
  EXPECT_NE(output.find("| tiny |"), std::string::npos) << output;
  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir / "play.json"));
  ASSERT_EQ(j.at("packs").size(), 1u);
  const auto& p = j["packs"][0];
  EXPECT_EQ(p.at("played").at("frames"), 3);  // 4 diagonal frames, the first reported apart
  for (const char* field : {"avg_ms", "worst_ms", "startup_ms"})
    EXPECT_GT(p.at("played").at(field).get<double>(), 0.0) << field;
  EXPECT_GE(p.at("played").at("worst_ms").get<double>(), p.at("played").at("avg_ms").get<double>());
  EXPECT_GT(p.at("predecoded").at("avg_ms").get<double>(), 0.0);
  EXPECT_EQ(p.at("predecoded").at("images_decoded_per_frame").get<double>(), 0.0);
  EXPECT_GT(p.at("played").at("images_decoded_per_frame").get<double>(), 0.0);
  EXPECT_GT(p.at("played").at("stages").at("draw_ms").get<double>(), 0.0);
}

}  // namespace
}  // namespace rayfold
