// `rayfold-compile report` as a user runs it, on played folders made here: frames that are the
// gold frames themselves, frames perturbed by known amounts (the report's PSNR must be the one
// computed here), several runs (one plot point each), and bad inputs (one error line, exit 65,
// no report written). The content is a tiny space of the demo scene compiled once with
// `rayfold-compile all` into the build tree (test-cache/report), behind a lock and a stamp of
// the program, shaders and inputs, as the encode tests do.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "engine/image/png.h"
#include "engine/trace/gold_layers.h"
#include "tests/support/test_paths.h"
#include "tests/support/tiny_space.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kWidth = 64, kHeight = 48, kViews = 4, kLights = 2, kSamples = kViews * kLights;
constexpr uint64_t kRawBytes = uint64_t(kWidth) * kHeight * 3 * kSamples;

std::string compile() { return test::program("rayfold-compile").string(); }
fs::path demo_scene() { return test::source_dir() / "assets/demo/demo.glb"; }

std::string space_text() {
  return test::tiny_demo_space({.width = kWidth, .height = kHeight, .views = kViews, .lights = kLights});
}

std::vector<std::string> error_lines(const std::string& output) {
  std::vector<std::string> errors;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);)
    if (line.find("rayfold-compile: error: ") == 0) errors.push_back(line);
  return errors;
}

// The numbers the page embeds for scripts.
json report_data(const fs::path& html_file) {
  const std::string html = read_text_file(html_file);
  const std::string open = "<script type=\"application/json\" id=\"rayfold-report\">";
  const size_t begin = html.find(open);
  if (begin == std::string::npos) return json();
  const size_t end = html.find("</script>", begin);
  return json::parse(html.substr(begin + open.size(), end - begin - open.size()));
}

std::vector<uint8_t> base64_decode(const std::string& text) {
  std::vector<uint8_t> out;
  uint32_t bits = 0;
  int count = 0;
  for (char c : text) {
    int v = c >= 'A' && c <= 'Z'   ? c - 'A'
            : c >= 'a' && c <= 'z' ? c - 'a' + 26
            : c >= '0' && c <= '9' ? c - '0' + 52
            : c == '+'             ? 62
            : c == '/'             ? 63
                                   : -1;
    if (v < 0) break;
    bits = bits << 6 | uint32_t(v);
    if ((count += 6) >= 8) {
      count -= 8;
      out.push_back(uint8_t(bits >> count & 0xff));
    }
  }
  return out;
}

// PSNR (peak 255) computed here, independently of the program.
double psnr(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return 10 * std::log10(255.0 * 255.0 * double(a.size()) / sum);
}

void write_frame(const fs::path& file, const std::vector<uint8_t>& rgb, int width, int height) {
  Image image(width, height);
  for (size_t p = 0; p < image.pixel_count(); ++p)
    image.pixels()[p] = glm::vec4(rgb[3 * p] / 255.0f, rgb[3 * p + 1] / 255.0f, rgb[3 * p + 2] / 255.0f, 1.0f);
  write_png(file, image, PngEncoding::Linear);
}

class Report : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    const test::CachedWork cached =
        test::cached_work("report", space_text(), {"all {space} --work {work} -o {dir}/content.rfpack --ratio 10"});
    cache_ = cached.dir;
    ready_ = cached.ready;
    setup_output_ = cached.output;
  }

  void SetUp() override { ASSERT_TRUE(ready_) << "compiling the shared space failed:\n" << setup_output_; }

  static std::string space() { return (cache_ / "space.json").string(); }
  static fs::path work() { return cache_ / "work"; }
  static fs::path pack() { return cache_ / "content.rfpack"; }

  // The gold display frame of a sample, encoded here rather than by the code under test: each
  // linear value clamped to [0, 1], raised to 1/2.2 (the space's gamma, a float 2.2 as the space
  // stores it) and rounded to the nearest of 255 steps, in the float precision the documented
  // 8-bit frames use, so that rounding ties fall as the report's own gold frames do.
  static std::vector<uint8_t> gold(size_t sample) {
    const GoldLayers layers = read_gold_layers(work() / "samples" / std::to_string(sample) / "gold.exr");
    const Image& linear = layers.combined;
    std::vector<uint8_t> bytes(linear.pixel_count() * 3);
    for (size_t p = 0; p < linear.pixel_count(); ++p)
      for (int c = 0; c < 3; ++c) {
        const float v = std::min(std::max(linear.pixels()[p][c], 0.0f), 1.0f);
        const float encoded = float(std::pow(double(v), 1.0 / double(2.2f)));
        bytes[3 * p + size_t(c)] = uint8_t(std::lround(255.0f * encoded));
      }
    return bytes;
  }

  // The diagonal of the 4 × 2 space with 4 frames: frame i at i/3 of each range, so views 0-3 and
  // lights 0, 0.33, 0.67, 1 (nearest 0, 0, 1, 1).
  static std::vector<size_t> diagonal_samples() { return {0, 1, 6, 7}; }

  // A played folder as `rayfold-play --headless` writes one, with the given frames.
  fs::path played(const std::string& name, const fs::path& pack_file, const std::vector<std::vector<uint8_t>>& frames,
                  int width = kWidth, int height = kHeight) const {
    const fs::path dir = dir_ / name;
    fs::create_directories(dir);
    json per_frame = json::array();
    const std::vector<size_t> samples = diagonal_samples();
    for (size_t i = 0; i < frames.size(); ++i) {
      write_frame(dir / fmt::format("frame-{:04}.png", i), frames[i], width, height);
      const double t = double(i) / double(frames.size() - 1);
      per_frame.push_back({{"frame", i},
                           {"point", {t * (kViews - 1), t * (kLights - 1)}},
                           {"sample", samples[i]},
                           {"ms", 2.0 + double(i)},
                           {"draw_ms", 0.5}});
    }
    const json timing = {
        {"pack", pack_file.string()},
        {"width", width},
        {"height", height},
        {"frames", frames.size()},
        {"avg_ms", 3.5},
        {"median_ms", 3.5},
        {"worst_ms", 5.0},
        {"stages", {{"entropy_decode_ms", 1.0}, {"gpu_decode_ms", 0.5}, {"additions_ms", 0.25}, {"draw_ms", 0.5}}},
        {"per_frame", per_frame},
        {"cache", {{"hits", 10}, {"misses", 3}}}};
    std::ofstream(dir / "timing.json") << timing.dump(2);
    return dir;
  }

  static std::vector<std::vector<uint8_t>> gold_frames() {
    std::vector<std::vector<uint8_t>> frames;
    for (size_t s : diagonal_samples()) frames.push_back(gold(s));
    return frames;
  }

  int report(const std::vector<fs::path>& dirs, const fs::path& out, std::string* output) const {
    std::string command = compile() + " report " + space() + " --work " + work().string();
    for (const fs::path& d : dirs) command += " --play " + d.string();
    return test::run_command(command + " -o " + out.string(), output);
  }

  test::ScratchDir dir_;
  static inline fs::path cache_;
  static inline bool ready_ = false;
  static inline std::string setup_output_;
};

TEST_F(Report, GoldFramesPlayedBackAreInfinitePsnrAndTheSizesAreThePacks) {
  const fs::path dir = played("play", pack(), gold_frames()), out = dir_ / "report.html";
  std::string output;
  ASSERT_EQ(report({dir}, out, &output), 0) << output;
  const json data = report_data(out);
  ASSERT_TRUE(data.is_object()) << "no embedded report data";
  EXPECT_EQ(data.at("raw_bytes").get<uint64_t>(), kRawBytes);
  ASSERT_EQ(data.at("runs").size(), 1u);
  const json& run = data.at("runs")[0];
  ASSERT_EQ(run.at("per_frame").size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    const json& f = run.at("per_frame")[i];
    EXPECT_EQ(f.at("psnr_db"), "inf") << i;
    EXPECT_EQ(f.at("mse").get<double>(), 0.0) << i;
    EXPECT_EQ(f.at("sample").get<size_t>(), diagonal_samples()[i]);
    EXPECT_DOUBLE_EQ(f.at("ms").get<double>(), 2.0 + double(i));
  }
  EXPECT_EQ(run.at("mean_psnr_db"), "inf");
  EXPECT_EQ(run.at("pooled_psnr_db"), "inf");

  // The sizes are the pack's, and the ratio is the one encode reported for it.
  const json encode = json::parse(read_text_file(work() / "report.json")).at("encode");
  EXPECT_EQ(run.at("file_bytes").get<uint64_t>(), fs::file_size(pack()));
  EXPECT_EQ(run.at("bytes").get<uint64_t>(), encode.at("bytes").get<uint64_t>());
  EXPECT_NEAR(run.at("ratio").get<double>(), encode.at("achieved_ratio").get<double>(), 1e-9);
  EXPECT_NEAR(run.at("ratio").get<double>(), double(kRawBytes) / run.at("bytes").get<double>(), 1e-9);
  EXPECT_EQ(run.at("scene_bytes").get<uint64_t>(), fs::file_size(demo_scene()));
  EXPECT_EQ(run.at("space_bytes").get<uint64_t>(), space_text().size());
  uint64_t layers = 0;
  for (const char* layer : {"diffuse", "specular", "local", "distant"})
    layers += run.at("layers").at(layer).get<uint64_t>();
  uint64_t levels = 0;
  for (const json& l : run.at("levels")) levels += l.get<uint64_t>();
  EXPECT_EQ(levels, layers);
  EXPECT_EQ(layers + run.at("metadata_bytes").get<uint64_t>(), run.at("bytes").get<uint64_t>());
  uint64_t encoded = 0;
  for (const char* layer : {"diffuse", "specular", "local", "distant"})
    encoded += encode.at("bytes_per").at("layers").at(layer).get<uint64_t>();
  EXPECT_EQ(layers, encoded);
  EXPECT_DOUBLE_EQ(run.at("avg_ms").get<double>(), 3.5);

  // Self-contained: eight embedded PNGs (gold and played of four frames), one inline SVG plot
  // with one point, nothing fetched from elsewhere. The first image is the gold frame of sample 0.
  const std::string html = read_text_file(out);
  const std::regex uri("src=\"data:image/png;base64,([A-Za-z0-9+/=]+)\"");
  std::vector<std::string> images;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), uri); it != std::sregex_iterator(); ++it)
    images.push_back((*it)[1].str());
  ASSERT_EQ(images.size(), 8u);
  const std::vector<uint8_t> png = base64_decode(images[0]);
  const Image first = decode_image_bytes(std::as_bytes(std::span(png)), false);
  ASSERT_EQ(first.width(), kWidth);
  ASSERT_EQ(first.height(), kHeight);
  const std::vector<uint8_t> gold0 = gold(0);
  size_t differing = 0;
  for (size_t p = 0; p < first.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c)
      differing += uint8_t(std::lround(first.pixels()[p][c] * 255)) != gold0[3 * p + size_t(c)];
  EXPECT_EQ(differing, 0u);
  size_t svgs = 0, circles = 0;
  for (size_t p = 0; (p = html.find("<svg", p)) != std::string::npos; ++p) ++svgs;
  for (size_t p = 0; (p = html.find("<circle", p)) != std::string::npos; ++p) ++circles;
  EXPECT_EQ(svgs, 1u);
  EXPECT_EQ(circles, 1u);
  EXPECT_EQ(html.find("http://www.w3.org/2000/svg"), html.find("http")) << "the only URL is the SVG namespace";
  EXPECT_EQ(html.find("href="), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  // `all` made the vase's maps (the demo's reflector): their section names it and what the pack
  // spent on its distant map, as the work directory's report says.
  const json work_report = json::parse(read_text_file(work() / "report.json"));
  const size_t maps = html.find("<h2>Environment maps</h2>");
  ASSERT_NE(maps, std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">vase</td>", maps), std::string::npos);
  const uint64_t distant =
      work_report.at("encode").at("bytes_per").at("objects").at("vase").at("distant").at("bytes").get<uint64_t>();
  EXPECT_NE(html.find(fmt::format("<td>{}</td></tr>", distant), maps), std::string::npos) << distant;
}

TEST_F(Report, PerturbedFramesHaveThePsnrComputedHere) {
  // Frame i gets +(3 + 4i) on every channel of its top 8 rows and −(2 + i) on the green of its
  // left 10 columns (clamped to 0..255, so the difference is measured on the written bytes).
  std::vector<std::vector<uint8_t>> frames = gold_frames(), reference = frames;
  std::vector<double> expected;
  for (size_t i = 0; i < frames.size(); ++i) {
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x)
        for (int c = 0; c < 3; ++c) {
          uint8_t& v = frames[i][size_t(3 * (y * kWidth + x) + c)];
          int d = (y < 8 ? 3 + 4 * int(i) : 0) - (x < 10 && c == 1 ? 2 + int(i) : 0);
          v = uint8_t(std::clamp(int(v) + d, 0, 255));
        }
    expected.push_back(psnr(frames[i], reference[i]));
  }
  const fs::path dir = played("play", pack(), frames), out = dir_ / "report.html";
  std::string output;
  ASSERT_EQ(report({dir}, out, &output), 0) << output;
  const json run = report_data(out).at("runs").at(0);
  double mean = 0, mse = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    ASSERT_TRUE(std::isfinite(expected[i]));
    EXPECT_NEAR(run.at("per_frame")[i].at("psnr_db").get<double>(), expected[i], 0.01) << "frame " << i;
    mean += expected[i] / double(frames.size());
    mse += std::pow(10.0, -expected[i] / 10) / double(frames.size());
  }
  EXPECT_NEAR(run.at("mean_psnr_db").get<double>(), mean, 0.01);
  EXPECT_NEAR(run.at("pooled_psnr_db").get<double>(), -10 * std::log10(mse), 0.01);
  EXPECT_NEAR(run.at("min_psnr_db").get<double>(), *std::min_element(expected.begin(), expected.end()), 0.01);
  // The page shows the same numbers to two decimals.
  const std::string html = read_text_file(out);
  EXPECT_NE(html.find(fmt::format("<td>{:.2f}</td>", expected[2])), std::string::npos) << expected[2];
}

TEST_F(Report, SeveralRunsOnePointEachAndTheSameBytesTwice) {
  // A second pack of the same content at twice the ratio (encoded in a copy of the work
  // directory, since encode writes its report there).
  const fs::path copy = dir_ / "work", pack20 = dir_ / "ratio20.rfpack";
  fs::copy(work(), copy, fs::copy_options::recursive);
  std::string output;
  ASSERT_EQ(test::run_command(compile() + " encode " + space() + " --work " + copy.string() + " -o " + pack20.string() +
                                  " --ratio 20 --no-evaluate",
                              &output),
            0)
      << output;
  std::vector<std::vector<uint8_t>> frames = gold_frames();
  frames[0][0] ^= 0x40;  // one value off by 64: finite PSNR
  const fs::path a = played("play-10", pack(), frames), b = played("play-20", pack20, gold_frames());
  const fs::path out = dir_ / "report.html", again = dir_ / "again.html";
  ASSERT_EQ(report({a, b}, out, &output), 0) << output;
  ASSERT_EQ(report({a, b}, again, &output), 0) << output;
  EXPECT_TRUE(read_file(out) == read_file(again)) << "same inputs, same bytes";
  const json data = report_data(out);
  ASSERT_EQ(data.at("runs").size(), 2u);
  const double ratio10 = data["runs"][0].at("ratio").get<double>(), ratio20 = data["runs"][1].at("ratio").get<double>();
  EXPECT_LE(std::abs(ratio10 / 10 - 1), 0.03) << ratio10;
  EXPECT_LE(std::abs(ratio20 / 20 - 1), 0.03) << ratio20;
  // One value off by 64 in one of four frames: MSE 64² / (w·h·3), frame PSNR from that.
  const double one = 10 * std::log10(255.0 * 255.0 * kWidth * kHeight * 3 / (64.0 * 64.0));
  EXPECT_NEAR(data["runs"][0]["per_frame"][0].at("psnr_db").get<double>(), one, 0.01);
  EXPECT_EQ(data["runs"][0].at("mean_psnr_db"), "inf");
  EXPECT_NEAR(data["runs"][0].at("pooled_psnr_db").get<double>(), one + 10 * std::log10(4.0), 0.01);
  const std::string html = read_text_file(out);
  size_t circles = 0;
  for (size_t p = 0; (p = html.find("<circle", p)) != std::string::npos; ++p) ++circles;
  EXPECT_EQ(circles, 2u);
  // Frames are shown for the first run only.
  size_t images = 0;
  for (size_t p = 0; (p = html.find("data:image/png;base64,", p)) != std::string::npos; ++p) ++images;
  EXPECT_EQ(images, 8u);
}

TEST_F(Report, BadInputsAreOneErrorLineAndNoReport) {
  const fs::path out = dir_ / "report.html";
  const auto expect_refused = [&](const std::vector<fs::path>& dirs, const std::string& needle,
                                  const std::string& what) {
    std::string output;
    EXPECT_EQ(report(dirs, out, &output), 65) << what << ": " << output;
    const std::vector<std::string> errors = error_lines(output);
    ASSERT_EQ(errors.size(), 1u) << what << ": " << output;
    EXPECT_NE(errors[0].find(needle), std::string::npos) << what << ": " << errors[0];
    EXPECT_FALSE(fs::exists(out)) << what;
    for (const auto& entry : fs::directory_iterator(dir_.path()))
      EXPECT_EQ(entry.path().filename().string().find("report.html"), std::string::npos)
          << what << ": " << entry.path();
  };
  const fs::path good = played("good", pack(), gold_frames());

  const fs::path no_timing = played("no-timing", pack(), gold_frames());
  fs::remove(no_timing / "timing.json");
  expect_refused({good, no_timing}, (no_timing / "timing.json").string(), "missing timing.json");

  const fs::path no_frame = played("no-frame", pack(), gold_frames());
  fs::remove(no_frame / "frame-0002.png");
  expect_refused({no_frame}, (no_frame / "frame-0002.png").string(), "missing frame");

  const fs::path small = played("small", pack(), gold_frames());
  write_frame(small / "frame-0001.png", std::vector<uint8_t>(32 * 24 * 3, 7), 32, 24);
  expect_refused({small}, "32x24", "frame of the wrong size");

  const fs::path no_pack = played("no-pack", dir_ / "nowhere.rfpack", gold_frames());
  expect_refused({no_pack}, (dir_ / "nowhere.rfpack").string(), "missing pack");

  const std::vector<std::byte> bytes = read_file(pack());
  const fs::path truncated = dir_ / "truncated.rfpack";
  std::ofstream(truncated, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size() / 2));
  const fs::path damaged = played("damaged", truncated, gold_frames());
  expect_refused({damaged}, truncated.string(), "truncated pack");

  const fs::path malformed = played("malformed", pack(), gold_frames());
  std::ofstream(malformed / "timing.json") << "{\"pack\": ";
  expect_refused({malformed}, (malformed / "timing.json").string(), "malformed timing.json");

  // Gold renders missing: a work directory without the played samples.
  std::string output;
  EXPECT_EQ(test::run_command(compile() + " report " + space() + " --work " + (dir_ / "empty").string() + " --play " +
                                  good.string() + " -o " + out.string(),
                              &output),
            65)
      << output;
  ASSERT_EQ(error_lines(output).size(), 1u) << output;
  EXPECT_NE(output.find("gold.exr"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(out));

  // And the good folder alone makes a report.
  ASSERT_EQ(report({good}, out, &output), 0) << output;
  EXPECT_TRUE(fs::exists(out));
}

}  // namespace
}  // namespace rayfold
