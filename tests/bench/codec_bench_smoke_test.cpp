// The codec benchmark's smoke run: tiny images; the JSON has its curves and throughputs.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(CodecBench, SmokeRunWritesTheResults) {
  test::ScratchDir dir;
  const std::string command = test::program("rayfold-bench-codec").string() + " --smoke --out " + dir.path().string();
  std::string output;
  ASSERT_EQ(test::run_command(command, &output), 0) << output;
  EXPECT_NE(output.find("PSNR"), std::string::npos) << "prints its table: " << output;

  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir / "codec.json"));
  EXPECT_EQ(j.at("benchmark"), "codec");
  ASSERT_EQ(j.at("images").size(), 2u);
  for (const auto& image : j.at("images")) {
    EXPECT_EQ(image.at("width"), 32);
    for (const char* codec : {"dct", "wavelet"}) {
      const auto& c = image.at("codecs").at(codec);
      EXPECT_GE(c.at("rate_distortion").size(), 12u);
      EXPECT_GT(c.at("rate_distortion").back().at("psnr_db").get<double>(), 50.0);
      EXPECT_GT(c.at("timing").at(0).at("decode_texels_per_second").get<double>(), 0.0);
    }
    EXPECT_GT(image.at("codecs").at("dct").at("timing").at(0).at("entropy_decode_texels_per_second").get<double>(),
              0.0);
    EXPECT_GT(image.at("codecs").at("dct").at("timing").at(0).at("dequantize_idct_texels_per_second").get<double>(),
              0.0);
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "codec.md"));
}

}  // namespace
}  // namespace rayfold
