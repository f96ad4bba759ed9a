// rayfold-bench-codec: the level codecs' figures (docs/design.md, "Texture compression", "Figures"). For each image of
// a set — synthetic by default (a smooth, textured top level in [0, 1] and a signed Laplacian-like
// residual), or EXR textures given with --input (gamma 1/2.2, and their one-level Laplacian
// detail) — it measures each codec's rate–distortion curve over its quality ladder
// (quality, bytes, bits per texel, PSNR with peak 1) and single-thread throughputs in texels per
// second on one core: encode, and decode split, for the DCT codec, into the entropy decode (CPU)
// and the dequantize + inverse DCT (the half a compute shader runs). Each time is the best of
// several repeats. Writes DIR/codec.json and a markdown table DIR/codec.md.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/codec/dct_codec.h"
#include "engine/codec/level_codec.h"
#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/program.h"
#include "engine/image/exr.h"
#include "engine/image/metrics.h"
#include "tests/support/synthetic_levels.h"

namespace rayfold {
namespace {

using codec::LevelCodec;
using codec::LevelImage;

struct Options {
  std::string out = "bench-results";
  uint32_t size = 512;
  bool smoke = false;
  std::vector<std::string> inputs;
};

struct NamedImage {
  std::string name;
  LevelImage image;
};

using codec::test::signed_residual;
using codec::test::smooth_textured;

// The image minus its 2×2 box average, upsampled by replication: one Laplacian-like detail level.
LevelImage detail_of(const LevelImage& image) {
  LevelImage detail(image.width, image.height);
  for (uint32_t y = 0; y < image.height; ++y)
    for (uint32_t x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const uint32_t x0 = x & ~1u, y0 = y & ~1u;
        const uint32_t x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
        const float mean =
            0.25f * (image.at(x0, y0, c) + image.at(x1, y0, c) + image.at(x0, y1, c) + image.at(x1, y1, c));
        detail.at(x, y, c) = image.at(x, y, c) - mean;
      }
  return detail;
}

std::vector<NamedImage> image_set(const Options& options) {
  std::vector<NamedImage> set;
  if (options.inputs.empty()) {
    set.push_back({"smooth-textured", smooth_textured(options.size, options.size)});
    set.push_back({"signed-residual", signed_residual(options.size, options.size)});
    return set;
  }
  for (const std::string& path : options.inputs) {
    const Image exr = read_exr_rgba(path);
    LevelImage image(uint32_t(exr.width()), uint32_t(exr.height()));
    for (int y = 0; y < exr.height(); ++y)
      for (int x = 0; x < exr.width(); ++x)
        for (int c = 0; c < 3; ++c) {
          const float v = exr.at(x, y)[c];
          image.at(uint32_t(x), uint32_t(y), c) = std::isfinite(v) ? std::pow(std::max(v, 0.0f), 1.0f / 2.2f) : 0.0f;
        }
    const std::string stem = std::filesystem::path(path).stem().string();
    set.push_back({stem + "-detail", detail_of(image)});
    set.push_back({stem, std::move(image)});
  }
  return set;
}

// Best single-thread seconds of one call over `repeats` calls.
double best_seconds(int repeats, const std::function<void()>& once) {
  double best = INFINITY;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    once();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

int run(const Options& options) {
  const std::vector<NamedImage> set = image_set(options);
  const int repeats = options.smoke ? 2 : 7;
  nlohmann::json images = nlohmann::json::array();
  std::string table =
      "| image | codec | quality | bytes | bits/texel | PSNR dB |\n| --- | --- | ---: | ---: | ---: | ---: |\n";
  std::string speed =
      "| image | codec | quality | bytes | encode Mtexel/s | decode Mtexel/s | entropy decode Mtexel/s | "
      "dequantize+IDCT Mtexel/s |\n"
      "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const NamedImage& named : set) {
    const LevelImage& image = named.image;
    const double texels = double(image.texels());
    nlohmann::json codecs = nlohmann::json::object();
    for (LevelCodec codec : {LevelCodec::Dct, LevelCodec::Wavelet}) {
      const std::vector<double> ladder = codec::quality_ladder(codec);
      const std::vector<codec::RatePoint> curve = codec::rate_distortion_curve(image, codec, ladder);
      nlohmann::json points = nlohmann::json::array();
      for (const codec::RatePoint& p : curve) {
        const double psnr = psnr_db(p.mse);
        nlohmann::json point = {{"quality", p.quality},
                                {"bytes", p.bytes},
                                {"bits_per_texel", 8.0 * double(p.bytes) / texels},
                                {"mse", p.mse},
                                {"psnr_db", std::isfinite(psnr) ? psnr : 999.0}};
        if (codec == LevelCodec::Dct) point["estimated_bytes"] = codec::estimate_dct_bytes(image, p.quality);
        points.push_back(point);
        table += fmt::format("| {} {}×{} | {} | {} | {} | {:.3f} | {:.2f} |\n", named.name, image.width, image.height,
                             codec::to_string(codec), p.quality, p.bytes, 8.0 * double(p.bytes) / texels, psnr);
      }
      // Throughput at a mid-ladder quality (≈ 35 dB) and a high one (≈ 53 dB).
      nlohmann::json timings = nlohmann::json::array();
      for (const double quality : {14.0, 24.0}) {
        std::vector<uint8_t> stream;
        const double encode = best_seconds(repeats, [&] { stream = codec::encode_level(image, codec, quality); });
        LevelImage decoded;
        const double decode = best_seconds(repeats, [&] { decoded = codec::decode_level(stream); });
        nlohmann::json timing = {{"quality", quality},
                                 {"bytes", stream.size()},
                                 {"repeats", repeats},
                                 {"threads", 1},
                                 {"encode_seconds", encode},
                                 {"decode_seconds", decode},
                                 {"encode_texels_per_second", texels / encode},
                                 {"decode_texels_per_second", texels / decode}};
        std::string split = "| – | – |";
        if (codec == LevelCodec::Dct) {
          codec::DctCoefficients k;
          const double entropy = best_seconds(repeats, [&] { k = codec::entropy_decode_dct(stream); });
          const double idct = best_seconds(repeats, [&] { decoded = codec::dequantize_inverse_dct(k); });
          timing["entropy_decode_seconds"] = entropy;
          timing["entropy_decode_texels_per_second"] = texels / entropy;
          timing["dequantize_idct_seconds"] = idct;
          timing["dequantize_idct_texels_per_second"] = texels / idct;
          split = fmt::format("| {:.1f} | {:.1f} |", texels / entropy / 1e6, texels / idct / 1e6);
        }
        speed += fmt::format("| {} {}×{} | {} | {} | {} | {:.1f} | {:.1f} {}\n", named.name, image.width, image.height,
                             codec::to_string(codec), quality, stream.size(), texels / encode / 1e6,
                             texels / decode / 1e6, split);
        timings.push_back(timing);
      }
      codecs[codec::to_string(codec)] = {{"rate_distortion", points}, {"timing", timings}};
    }
    images.push_back({{"name", named.name}, {"width", image.width}, {"height", image.height}, {"codecs", codecs}});
  }
  const nlohmann::json report = {{"benchmark", "codec"},
                                 {"smoke", options.smoke},
                                 {"psnr_peak", 1.0},
                                 {"throughput_unit", "texels per second, one thread, best of repeats"},
                                 {"images", images}};
  const std::filesystem::path dir(options.out);
  std::filesystem::create_directories(dir);
  write_text_file_atomic(dir / "codec.json", report.dump(2) + "\n");
  write_text_file_atomic(dir / "codec.md", table + "\n" + speed);
  fmt::print("{}\n{}\nwrote {}\n", table, speed, (dir / "codec.json").string());
  return 0;
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-codec", [&] {
    Options options;
    CLI::App app{"Rate–distortion curves and decode throughput of the level codecs.", "rayfold-bench-codec"};
    app.add_option("--out", options.out, "directory of codec.json and codec.md")->capture_default_str();
    app.add_option("--size", options.size, "side of the synthetic images")
        ->capture_default_str()
        ->check(CLI::Range(1u, codec::kMaxLevelSide));
    app.add_option("--input", options.inputs, "EXR textures to code instead of the synthetic set");
    app.add_flag("--smoke", options.smoke, "tiny sizes and few repeats (the smoke test)");
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    if (options.smoke) options.size = std::min(options.size, 32u);
    return run(options);
  });
}
