// `rayfold-compile encode`, `inspect` and `all` as a user runs them, on a tiny space of the demo
// scene: 64×48 frames, 4 orbit views × 2 light positions, 4 paths per pixel. Checks that the
// target size is met, the report's figures add up, packs are deterministic, damaged packs and
// bad inputs are refused with the documented exit codes, and `all` resumes a finished compile.
//
// Every test is its own process under ctest, so the render and infer they share are kept in
// the build tree (test-cache/encode) behind a lock and a stamp of the program, shaders and inputs; each
// test works on its own copy, since encode writes report.json into the work directory.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/codec/rfpack.h"
#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"
#include "tests/support/tiny_space.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kSamples = 8;
constexpr uint64_t kRawBytes = 64ull * 48 * 3 * kSamples;  // what a target ratio is against

std::string compile() { return test::program("rayfold-compile").string(); }
fs::path demo_scene() { return test::source_dir() / "assets/demo/demo.glb"; }

std::string space_text() { return test::tiny_demo_space({}); }

// How far below the pack's own uncompressed ceiling (inferred_psnr_db, the frames drawn from the
// inferred textures) the played frames may fall at 10:1. Measured on this space: DCT 22.01 dB
// against 23.27 (1.26 below), wavelet 21.47 against 23.29 on samples 0, 5, 7 (1.82 below),
// decimated once 21.32 against 23.27 (1.95 below); each margin is that plus about 0.5 dB.
constexpr double kRatio10DctMarginDb = 1.8;
constexpr double kRatio10WaveletMarginDb = 2.3;
constexpr double kDecimate1MarginDb = 2.5;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The program's error lines (`rayfold-compile: error: ...`); progress and log lines may precede them.
std::vector<std::string> error_lines(const std::string& output) {
  std::vector<std::string> errors;
  for (const std::string& line : lines_of(output))
    if (line.find("rayfold-compile: error: ") == 0) errors.push_back(line);
  return errors;
}

void write_bytes(const fs::path& path, const std::vector<std::byte>& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

class Encode : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Default infer settings, which `all` uses too, so that `all` finds everything up to date.
    const test::CachedWork cached =
        test::cached_work("encode", space_text(), {"render {space} --work {work}", "infer {space} --work {work}"});
    cache_ = cached.dir;
    ready_ = cached.ready;
    setup_output_ = cached.output;
  }

  void SetUp() override { ASSERT_TRUE(ready_) << "render + infer of the shared space failed:\n" << setup_output_; }

  static std::string space() { return (cache_ / "space.json").string(); }

  // A private copy of the rendered and inferred work directory.
  fs::path copy_work() const {
    const fs::path work = dir_ / "work";
    fs::copy(cache_ / "work", work, fs::copy_options::recursive);
    return work;
  }

  static int encode(const fs::path& work, const std::string& args, std::string* output) {
    return test::run_command(compile() + " encode " + space() + " --work " + work.string() + " " + args, output);
  }

  static json encode_section(const fs::path& work) {
    return json::parse(read_text_file(work / "report.json")).at("encode");
  }

  static double ratio_error(const json& e) {
    return e.at("achieved_ratio").get<double>() / e.at("target_ratio").get<double>() - 1;
  }

  test::ScratchDir dir_;
  static inline fs::path cache_;
  static inline bool ready_ = false;
  static inline std::string setup_output_;
};

TEST_F(Encode, RatioTargetIsMetAndTheReportAddsUp) {
  const fs::path work = copy_work(), pack = dir_ / "ratio10.rfpack";
  std::string output;
  ASSERT_EQ(encode(work, "-o " + pack.string() + " --ratio 10", &output), 0) << output;
  ASSERT_TRUE(fs::exists(pack));
  const json e = encode_section(work);
  for (const char* key : {"target_ratio",
                          "target_bytes",
                          "achieved_ratio",
                          "bytes",
                          "file_bytes",
                          "file_ratio",
                          "scene_bytes",
                          "raw_bytes",
                          "codec",
                          "adaptive",
                          "alpha",
                          "gamma",
                          "blocks",
                          "images",
                          "images_dropped",
                          "allocation",
                          "seconds",
                          "bytes_per",
                          "psnr_db",
                          "inferred_psnr_db",
                          "inferred_rebuilt_mips_psnr_db",
                          "evaluated_samples",
                          "frames"})
    EXPECT_TRUE(e.contains(key)) << key;
  EXPECT_EQ(e.at("raw_bytes").get<uint64_t>(), kRawBytes);
  EXPECT_EQ(e.at("target_bytes").get<uint64_t>(), uint64_t(std::llround(double(kRawBytes) / 10)));
  EXPECT_NEAR(e.at("target_ratio").get<double>(), 10.0, 1e-3);
  EXPECT_LE(std::abs(ratio_error(e)), 0.03) << e.dump();
  const uint64_t bytes = e.at("bytes").get<uint64_t>();
  EXPECT_LE(bytes, e.at("target_bytes").get<uint64_t>());
  EXPECT_NEAR(e.at("achieved_ratio").get<double>(), double(kRawBytes) / double(bytes), 1e-9);

  // The whole file is the counted bytes plus the scene and the space, which do not count.
  EXPECT_EQ(e.at("file_bytes").get<uint64_t>(), fs::file_size(pack));
  EXPECT_EQ(e.at("scene_bytes").get<uint64_t>(), fs::file_size(demo_scene()));
  EXPECT_EQ(e.at("file_bytes").get<uint64_t>(), bytes + e.at("scene_bytes").get<uint64_t>() + space_text().size());
  EXPECT_NEAR(e.at("file_ratio").get<double>(), double(kRawBytes) / double(fs::file_size(pack)), 1e-9);
  EXPECT_EQ(e.at("codec").get<std::string>(), "dct");
  EXPECT_TRUE(e.at("adaptive").get<bool>());
  EXPECT_DOUBLE_EQ(e.at("alpha").get<double>(), 1.25);
  EXPECT_NEAR(e.at("gamma").get<double>(), 2.2, 1e-6);
  EXPECT_GT(e.at("blocks").get<int>(), 0);
  EXPECT_LE(e.at("images_dropped").get<int>(), e.at("images").get<int>());
  EXPECT_GT(e.at("allocation").at("lambda").get<double>(), 0.0);
  EXPECT_GT(e.at("allocation").at("mean_object_mse").get<double>(), 0.0);
  EXPECT_TRUE(e.at("allocation").at("capped_objects").is_array());
  EXPECT_TRUE(e.at("allocation").at("cap_met").is_boolean());
  const json& seconds = e.at("seconds");
  for (const char* stage : {"measure", "allocate", "code"}) {
    EXPECT_GE(seconds.at(stage).get<double>(), 0.0) << stage;
    EXPECT_LE(seconds.at(stage).get<double>(), seconds.at("total").get<double>()) << stage;
  }

  // Image bytes per object, per layer and per level are three views of the same sum, and with the
  // metadata they are the counted bytes.
  const json& per = e.at("bytes_per");
  uint64_t objects = 0, layers = 0, levels = 0;
  for (const auto& [object, by_layer] : per.at("objects").items())
    for (const auto& [layer, entry] : by_layer.items()) {
      uint64_t sum = 0;
      for (const json& level : entry.at("levels")) sum += level.get<uint64_t>();
      EXPECT_EQ(sum, entry.at("bytes").get<uint64_t>()) << object << "." << layer;
      objects += sum;
    }
  for (const char* layer : {"diffuse", "specular"}) layers += per.at("layers").at(layer).get<uint64_t>();
  for (const json& level : per.at("levels")) levels += level.get<uint64_t>();
  EXPECT_EQ(objects, layers);
  EXPECT_EQ(levels, layers);
  EXPECT_EQ(layers + per.at("metadata").get<uint64_t>(), bytes);
  EXPECT_GT(layers, 0u);
  EXPECT_TRUE(per.at("objects").contains("floor"));
  EXPECT_FALSE(per.at("objects").contains("ceiling")) << "no sample sees the ceiling, so it has no blocks";

  // The decoded content cannot look better than the textures it was coded from (beyond noise),
  // and at 10:1 it comes close to that uncompressed ceiling.
  const double psnr = e.at("psnr_db").get<double>(), inferred = e.at("inferred_psnr_db").get<double>();
  std::printf("ratio 10, DCT: played %.2f dB, uncompressed ceiling %.2f dB\n", psnr, inferred);
  EXPECT_TRUE(std::isfinite(psnr));
  EXPECT_GE(psnr, inferred - kRatio10DctMarginDb) << "ceiling " << inferred;
  EXPECT_LE(psnr, inferred + 0.5);
  const double rebuilt = e.at("inferred_rebuilt_mips_psnr_db").get<double>();
  EXPECT_TRUE(std::isfinite(rebuilt));
  EXPECT_LE(psnr, rebuilt + 0.5);
  EXPECT_EQ(e.at("evaluated_samples").get<int>(), kSamples);
  ASSERT_EQ(e.at("frames").size(), size_t(kSamples));
  // Every frame has as many values, so the pooled PSNR is that of the frames' mean squared error.
  double mse = 0, inferred_mse = 0;
  for (int s = 0; s < kSamples; ++s) {
    const json& f = e.at("frames")[size_t(s)];
    EXPECT_EQ(f.at("sample").get<int>(), s);
    mse += std::pow(10.0, -f.at("psnr_db").get<double>() / 10) / kSamples;
    inferred_mse += std::pow(10.0, -f.at("inferred_psnr_db").get<double>() / 10) / kSamples;
  }
  EXPECT_NEAR(-10 * std::log10(mse), psnr, 1e-6);
  EXPECT_NEAR(-10 * std::log10(inferred_mse), inferred, 1e-6);
}

TEST_F(Encode, MoreBytesNeverLookWorse) {
  const fs::path work = copy_work();
  double psnr[2] = {0, 0};
  const char* ratios[2] = {"10", "15"};
  for (int i = 0; i < 2; ++i) {
    std::string output;
    ASSERT_EQ(encode(work, "-o " + (dir_ / "p.rfpack").string() + " --ratio " + ratios[i], &output), 0) << output;
    const json e = encode_section(work);
    EXPECT_LE(std::abs(ratio_error(e)), 0.03) << ratios[i] << ": " << e.dump();
    psnr[i] = e.at("psnr_db").get<double>();
  }
  EXPECT_GE(psnr[0], psnr[1] - 0.2) << "ratio 10 vs ratio 15";
}

TEST_F(Encode, ByteTargetIsMetAndNoEvaluateSkipsThePsnr) {
  const fs::path work = copy_work(), pack = dir_ / "bytes.rfpack";
  std::string output;
  ASSERT_EQ(encode(work, "-o " + pack.string() + " --bytes 9000 --no-evaluate", &output), 0) << output;
  const json e = encode_section(work);
  EXPECT_EQ(e.at("target_bytes").get<uint64_t>(), 9000u);
  EXPECT_NEAR(e.at("target_ratio").get<double>(), double(kRawBytes) / 9000, 1e-9);
  EXPECT_LE(e.at("bytes").get<uint64_t>(), 9000u);
  EXPECT_GE(e.at("bytes").get<double>(), 9000 * 0.97) << e.dump();
  for (const char* key :
       {"psnr_db", "inferred_psnr_db", "inferred_rebuilt_mips_psnr_db", "evaluated_samples", "frames"})
    EXPECT_FALSE(e.contains(key)) << key;
}

TEST_F(Encode, SamePackWhateverTheThreadCount) {
  const fs::path work = copy_work();
  for (const char* threads : {"1", "2"}) {
    std::string output;
    ASSERT_EQ(encode(work, "-o " + (dir_ / threads).string() + ".rfpack --ratio 10 --no-evaluate --threads " + threads,
                     &output),
              0)
        << output;
  }
  const std::vector<std::byte> one = read_file(dir_ / "1.rfpack"), two = read_file(dir_ / "2.rfpack");
  EXPECT_GT(one.size(), 0u);
  EXPECT_TRUE(one == two) << "sizes " << one.size() << " and " << two.size();
}

TEST_F(Encode, WaveletCodecMeetsTheTargetToo) {
  // Ratio 10 leaves the wavelet coder, whose smallest useful streams are larger than the DCT
  // coder's, enough room to land within 3% on this small content.
  const fs::path work = copy_work(), pack = dir_ / "wavelet.rfpack";
  std::string output;
  ASSERT_EQ(encode(work, "-o " + pack.string() + " --ratio 10 --codec wavelet --eval-samples 0,5,7", &output), 0)
      << output;
  const json e = encode_section(work);
  EXPECT_EQ(e.at("codec").get<std::string>(), "wavelet");
  EXPECT_LE(std::abs(ratio_error(e)), 0.03) << e.dump();
  const double psnr = e.at("psnr_db").get<double>(), inferred = e.at("inferred_psnr_db").get<double>();
  std::printf("ratio 10, wavelet: played %.2f dB, uncompressed ceiling %.2f dB\n", psnr, inferred);
  EXPECT_TRUE(std::isfinite(psnr));
  EXPECT_GE(psnr, inferred - kRatio10WaveletMarginDb) << "ceiling " << inferred;
  EXPECT_LE(psnr, inferred + 0.5);
  EXPECT_EQ(e.at("evaluated_samples").get<int>(), 3);
  ASSERT_EQ(e.at("frames").size(), 3u);
  EXPECT_EQ(e.at("frames")[1].at("sample").get<int>(), 5);
  // Every coded image is a wavelet stream.
  ASSERT_EQ(test::run_command(compile() + " inspect " + pack.string(), &output), 0) << output;
  EXPECT_NE(output.find("codecs: dct 0, wavelet "), std::string::npos) << output;
}

TEST_F(Encode, InspectListsEveryObjectLayerWithTheReportedBytes) {
  const fs::path work = copy_work(), pack = dir_ / "content.rfpack";
  std::string output;
  ASSERT_EQ(encode(work, "-o " + pack.string() + " --ratio 10 --no-evaluate", &output), 0) << output;
  const json per = encode_section(work).at("bytes_per").at("objects");
  ASSERT_EQ(test::run_command(compile() + " inspect " + pack.string(), &output), 0) << output;
  EXPECT_EQ(lines_of(output).at(0), pack.string());
  EXPECT_NE(output.find("64x48 frames, samples 4 2"), std::string::npos) << output;
  // "  floor diffuse: 2 blocks, 18 images (11 dropped), bytes per level 1567 1264 0"
  const std::regex row(
      R"(^  (\S+) (diffuse|specular): (\d+) blocks, (\d+) images \((\d+) dropped\), bytes per level ([\d ]+)$)");
  size_t rows = 0;
  for (const std::string& line : lines_of(output)) {
    std::smatch m;
    if (!std::regex_match(line, m, row)) continue;
    ++rows;
    ASSERT_TRUE(per.contains(m[1].str()) && per[m[1].str()].contains(m[2].str())) << line;
    std::vector<uint64_t> levels;
    std::istringstream in(m[6].str());
    for (uint64_t v; in >> v;) levels.push_back(v);
    EXPECT_EQ(json(levels), per[m[1].str()][m[2].str()].at("levels")) << line;
    EXPECT_LE(std::stoi(m[5].str()), std::stoi(m[4].str())) << line;
  }
  size_t expected = 0;
  for (const auto& [object, layers] : per.items()) expected += layers.size();
  EXPECT_EQ(rows, expected) << output;
}

TEST_F(Encode, InspectRefusesTruncatedAndFlippedCopies) {
  const fs::path work = copy_work(), pack = dir_ / "content.rfpack";
  std::string output;
  ASSERT_EQ(encode(work, "-o " + pack.string() + " --ratio 10 --no-evaluate", &output), 0) << output;
  const std::vector<std::byte> good = read_file(pack);
  const size_t n = good.size();
  const fs::path damaged = dir_ / "damaged.rfpack";
  const auto expect_refused = [&](const std::string& what) {
    std::string out;
    const int code = test::run_command(compile() + " inspect " + damaged.string(), &out);
    EXPECT_EQ(code, 65) << what << ": " << out;
    EXPECT_EQ(lines_of(out).size(), 1u) << what << ": " << out;
    EXPECT_EQ(out.find("rayfold-compile: error: "), 0u) << what << ": " << out;
    EXPECT_NE(out.find(damaged.string()), std::string::npos) << what << ": " << out;
  };
  for (size_t size : {size_t{0}, size_t{7}, size_t{100}, n / 2, n - 1}) {
    write_bytes(damaged, std::vector<std::byte>(good.begin(), good.begin() + std::ptrdiff_t(size)));
    expect_refused("truncated to " + std::to_string(size));
  }
  // The header, the chunk table, the middle of every chunk (docs/rfpack.md's table), the last
  // byte, and the first padding byte if there is one: every byte is checksummed or must be zero.
  std::vector<size_t> flips = {0, 20, 64, n - 1};
  const auto u64_at = [&](size_t at) {
    uint64_t v = 0;
    std::memcpy(&v, good.data() + at, sizeof v);
    return size_t(v);
  };
  const size_t table = u64_at(24), chunks = u64_at(32) & 0xffffffffu;
  ASSERT_LE(table + 32 * chunks, n);
  size_t end = table + 32 * chunks, nonempty = 0;
  bool padding = false;
  for (size_t c = 0; c < chunks; ++c) {
    const size_t offset = u64_at(table + 32 * c + 8), size = u64_at(table + 32 * c + 16);
    if (offset > end && !padding) {
      flips.push_back(end);
      padding = true;
    }
    if (size > 0) {
      flips.push_back(offset + size / 2);
      ++nonempty;
    }
    end = offset + size;
  }
  EXPECT_EQ(nonempty, chunks) << "no chunk of this pack is empty";
  for (size_t at : flips) {
    ASSERT_LT(at, n);
    std::vector<std::byte> bytes = good;
    bytes[at] ^= std::byte{0x10};
    write_bytes(damaged, bytes);
    expect_refused("byte " + std::to_string(at) + " flipped");
  }
}

TEST_F(Encode, BothOrNeitherTargetIsAUsageError) {
  const fs::path work = copy_work(), pack = dir_ / "out.rfpack";
  for (const char* args : {" --ratio 10 --bytes 9000", ""}) {
    std::string output;
    EXPECT_EQ(encode(work, "-o " + pack.string() + args, &output), 64) << args << ": " << output;
    EXPECT_EQ(error_lines(output).size(), 1u) << output;
    EXPECT_NE(output.find("--ratio"), std::string::npos) << output;
    EXPECT_FALSE(fs::exists(pack));
  }
}

TEST_F(Encode, UnknownCodecIsAUsageError) {
  const fs::path work = copy_work(), pack = dir_ / "out.rfpack";
  std::string output;
  EXPECT_EQ(encode(work, "-o " + pack.string() + " --ratio 10 --codec nope", &output), 64) << output;
  EXPECT_NE(output.find("'nope'"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(pack));
}

TEST_F(Encode, TargetBelowTheMetadataIsRefused) {
  const fs::path work = copy_work(), pack = dir_ / "out.rfpack";
  std::string output;
  // 74 bytes for everything: the block and image tables alone take kilobytes.
  EXPECT_EQ(encode(work, "-o " + pack.string() + " --ratio 1000 --no-evaluate", &output), 65) << output;
  const std::vector<std::string> errors = error_lines(output);
  ASSERT_EQ(errors.size(), 1u) << output;
  EXPECT_NE(errors[0].find("smaller than the content's metadata alone"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(pack));
}

TEST_F(Encode, WorkDirectoryWithoutInferOutputNamesTheStageToRun) {
  const fs::path pack = dir_ / "out.rfpack";
  std::string output;
  // Nothing at all, then everything but one texture.
  EXPECT_EQ(encode(dir_ / "empty", "-o " + pack.string() + " --ratio 10", &output), 65) << output;
  ASSERT_EQ(error_lines(output).size(), 1u) << output;
  EXPECT_NE(output.find("no charts"), std::string::npos) << output;
  EXPECT_NE(output.find("run `rayfold-compile infer`"), std::string::npos) << output;
  const fs::path work = copy_work();
  const fs::path texture = work / "samples/7/textures/vase.specular.exr";
  ASSERT_TRUE(fs::remove(texture));
  EXPECT_EQ(encode(work, "-o " + pack.string() + " --ratio 10", &output), 65) << output;
  ASSERT_EQ(error_lines(output).size(), 1u) << output;
  EXPECT_NE(output.find(texture.string()), std::string::npos) << output;
  EXPECT_NE(output.find("run `rayfold-compile infer`"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(pack));
}

TEST_F(Encode, MapsAtSomeSamplesButNotOthersNameTheStageToRun) {
  // The vase (the demo's reflector) gets maps at sample 0 alone: encode refuses, naming the
  // first sample without them, and writes nothing.
  const fs::path work = copy_work(), pack = dir_ / "out.rfpack";
  std::string output;
  ASSERT_EQ(test::run_command(compile() + " envmap " + space() + " --work " + work.string() + " --samples 0", &output),
            0)
      << output;
  EXPECT_EQ(encode(work, "-o " + pack.string() + " --ratio 10", &output), 65) << output;
  const std::vector<std::string> errors = error_lines(output);
  ASSERT_EQ(errors.size(), 1u) << output;
  EXPECT_NE(errors[0].find("sample 1 has no environment maps"), std::string::npos) << output;
  EXPECT_NE(errors[0].find("run `rayfold-compile envmap`"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(pack));
}

TEST_F(Encode, CorruptTextureIsBadInputAndWritesNothing) {
  const fs::path work = copy_work(), pack = dir_ / "out.rfpack";
  // A specular texture: only the encoder's first pass reads those, after the up-front checks.
  const fs::path texture = work / "samples/3/textures/walls.specular.exr";
  std::vector<std::byte> garbage = read_file(texture);
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = std::byte(uint8_t(i * 131 + 7));
  write_bytes(texture, garbage);
  std::string output;
  EXPECT_EQ(encode(work, "-o " + pack.string() + " --ratio 10", &output), 65) << output;
  const std::vector<std::string> errors = error_lines(output);
  ASSERT_EQ(errors.size(), 1u) << output;
  EXPECT_NE(errors[0].find(texture.string()), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(pack));
  EXPECT_FALSE(json::parse(read_text_file(work / "report.json")).contains("encode"));
}

TEST_F(Encode, AllResumesRenderAndInferAndEncodesTheSamePack) {
  const fs::path work = copy_work(), pack = dir_ / "all.rfpack", reference = dir_ / "encode.rfpack";
  std::string output;
  const auto gold_time = fs::last_write_time(work / "samples/0/gold.exr");
  const auto texture_time = fs::last_write_time(work / "samples/0/textures/floor.diffuse.exr");
  ASSERT_EQ(test::run_command(compile() + " all " + space() + " --work " + work.string() + " -o " + pack.string() +
                                  " --ratio 10 --no-evaluate",
                              &output),
            0)
      << output;
  const json report = json::parse(read_text_file(work / "report.json"));
  // Encode alone, after `all` has run every stage before it (envmap included).
  ASSERT_EQ(encode(work, "-o " + reference.string() + " --ratio 10 --no-evaluate", &output), 0) << output;
  EXPECT_EQ(report.at("render").at("skipped").get<int>(), kSamples);
  EXPECT_EQ(report.at("render").at("rendered").get<int>(), 0);
  EXPECT_EQ(report.at("infer").at("skipped").get<int>(), kSamples);
  EXPECT_EQ(report.at("infer").at("inferred").get<int>(), 0);
  EXPECT_EQ(fs::last_write_time(work / "samples/0/gold.exr"), gold_time);
  EXPECT_EQ(fs::last_write_time(work / "samples/0/textures/floor.diffuse.exr"), texture_time);
  EXPECT_LE(std::abs(ratio_error(report.at("encode"))), 0.03);
  EXPECT_TRUE(read_file(pack) == read_file(reference)) << "`all` encodes as `encode` does";
}

TEST_F(Encode, DecimateHalvesEveryChartAndTheFramesStillEvaluate) {
  const fs::path work = copy_work(), full = dir_ / "full.rfpack", half = dir_ / "half.rfpack",
                 zero = dir_ / "zero.rfpack";
  std::string output;
  ASSERT_EQ(encode(work, "-o " + full.string() + " --ratio 10 --no-evaluate", &output), 0) << output;
  ASSERT_EQ(encode(work, "-o " + zero.string() + " --ratio 10 --no-evaluate --decimate 0", &output), 0) << output;
  EXPECT_TRUE(read_file(full) == read_file(zero)) << "--decimate 0 is the default";
  ASSERT_EQ(encode(work, "-o " + half.string() + " --ratio 10 --decimate 1", &output), 0) << output;
  const json e = encode_section(work);
  EXPECT_EQ(e.at("decimate").get<int>(), 1);
  EXPECT_LE(std::abs(ratio_error(e)), 0.03) << e.dump();

  // Block for block (the same order), each chart is level 1 of the inferred one: half the size
  // and ⌈used / 2⌉ of the used region, never below 1; the mapping and the cut are unchanged.
  const codec::Rfpack a = codec::Rfpack::open(full), b = codec::Rfpack::open(half);
  ASSERT_EQ(a.info().blocks.size(), b.info().blocks.size());
  ASSERT_GT(a.info().blocks.size(), 0u);
  for (size_t i = 0; i < a.info().blocks.size(); ++i) {
    const codec::BlockChart &c = a.info().blocks[i].chart, &d = b.info().blocks[i].chart;
    EXPECT_EQ(a.info().blocks[i].object, b.info().blocks[i].object);
    EXPECT_EQ(d.width, std::max(1u, c.width / 2)) << i;
    EXPECT_EQ(d.height, std::max(1u, c.height / 2)) << i;
    EXPECT_EQ(d.used_width, std::max(1u, (c.used_width + 1) / 2)) << i;
    EXPECT_EQ(d.used_height, std::max(1u, (c.used_height + 1) / 2)) << i;
    EXPECT_EQ(d.mapping.uv_to_texture, c.mapping.uv_to_texture) << i;
    EXPECT_EQ(d.mapping.cut, c.mapping.cut) << i;
    EXPECT_EQ(d.mapping.cut_u, c.mapping.cut_u) << i;
    EXPECT_EQ(d.mapping.wraps_u, c.mapping.wraps_u) << i;
  }
  for (const codec::ImageEntry& image : b.info().images) {
    EXPECT_EQ(image.width, b.info().blocks[image.block].chart.width);
    EXPECT_EQ(image.height, b.info().blocks[image.block].chart.height);
  }
  EXPECT_GT(a.info().blocks[0].chart.width, 1u) << "a chart that can be halved";

  // The decoded content still plays: finite PSNR per frame, no better than the undecimated
  // inferred textures it came from (beyond noise), and within a few dB of them at half size.
  const double psnr = e.at("psnr_db").get<double>(), inferred = e.at("inferred_psnr_db").get<double>();
  std::printf("ratio 10, decimate 1: played %.2f dB, uncompressed ceiling %.2f dB\n", psnr, inferred);
  EXPECT_TRUE(std::isfinite(psnr));
  EXPECT_GE(psnr, inferred - kDecimate1MarginDb) << "ceiling " << inferred;
  EXPECT_LE(psnr, inferred + 0.5);
  ASSERT_EQ(e.at("frames").size(), size_t(kSamples));
  for (const json& f : e.at("frames"))
    EXPECT_TRUE(f.at("psnr_db").is_number() && std::isfinite(f.at("psnr_db").get<double>()));
}

}  // namespace
}  // namespace rayfold
