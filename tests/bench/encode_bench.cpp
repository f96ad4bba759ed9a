// rayfold-bench-encode: the compression figures (docs/design.md, "Figures") on a real compile. Runs
// `rayfold-compile render`, `infer` and `encode` (the programs a user runs; render and infer
// resume) and reads each encode's report: PSNR of the frames rasterized from the decoded content
// against the gold frames, at each target ratio, for both level codecs, with uniform instead of
// adaptive pyramids and with the lighting layers combined. Then the same gold frames, as 8-bit
// display frames, coded as video (x265 and SVT-AV1 through ffmpeg) along a zig-zag path through
// each parameter block with one I-frame per block, at the same total bytes: constant-QP encodes
// bracketing the target, PSNR interpolated in log bytes to it, computed here on the decoded raw
// frames (not by ffmpeg's psnr filter).

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/codec/content_raster.h"
#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/core/program.h"
#include "engine/image/metrics.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"
#include "tests/bench/bench_commands.h"

namespace rayfold {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct BenchOptions {
  fs::path space;
  std::vector<double> ratios{384, 768};
  int spp = 0;
  bool video = true;
  bool variants = true;  // uniform pyramids, combined layers, wavelet
  fs::path work = "bench-results/encode-work";
  fs::path out = "bench-results/encode.json";
};

using shell::quoted;
using shell::run;

// --- video baselines ---

struct VideoCodec {
  const char* name;
  const char* encoder;  // ffmpeg -c:v
  const char* pix_fmt;
  const char* format;  // raw elementary stream muxer: no container overhead in the bytes
  int qp_min, qp_max;
  std::string args(int qp, size_t frames) const {
    if (std::string(encoder) == "libx265")
      return fmt::format("-x265-params log-level=error:qp={}:keyint={}:min-keyint={}:scenecut=0", qp, frames + 1,
                         frames + 1);
    return fmt::format("-qp {} -g {} -svtav1-params rc=0", qp, frames + 1);
  }
};
const VideoCodec kVideoCodecs[] = {
    {"x265 (4:2:0)", "libx265", "yuv420p", "hevc", 0, 51},
    {"x265 (4:4:4)", "libx265", "yuv444p", "hevc", 0, 51},
    {"SVT-AV1 (4:2:0)", "libsvtav1", "yuv420p", "obu", 1, 63},
};

struct VideoPoint {
  int qp = 0;
  size_t bytes = 0;
  double sse = 0;  // over every frame of every block
};

class VideoBaseline {
 public:
  VideoBaseline(std::vector<std::vector<std::vector<uint8_t>>> blocks, uint32_t width, uint32_t height, fs::path dir)
      : blocks_(std::move(blocks)), width_(width), height_(height), dir_(std::move(dir)) {
    fs::create_directories(dir_);
    for (const auto& b : blocks_) values_ += double(b.size()) * width_ * height_ * 3;
  }

  // Every block coded at one QP; bytes and squared error over all of them.
  VideoPoint code(const VideoCodec& c, int qp) {
    VideoPoint p{qp, 0, 0};
    for (size_t b = 0; b < blocks_.size(); ++b) {
      const fs::path raw = dir_ / fmt::format("block{}.rgb", b), stream = dir_ / fmt::format("block{}.{}", b, c.format),
                     decoded = dir_ / fmt::format("block{}.decoded.rgb", b);
      std::vector<std::byte> bytes;
      for (const auto& frame : blocks_[b])
        bytes.insert(bytes.end(), reinterpret_cast<const std::byte*>(frame.data()),
                     reinterpret_cast<const std::byte*>(frame.data()) + frame.size());
      write_file_atomic(raw, bytes);
      run(fmt::format(
          "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s {}x{} -r 30 -i {} -c:v {} -pix_fmt {} {} -f {} {}",
          width_, height_, quoted(raw), c.encoder, c.pix_fmt, c.args(qp, blocks_[b].size()), c.format, quoted(stream)));
      run(fmt::format("ffmpeg -loglevel error -y -i {} -f rawvideo -pix_fmt rgb24 {}", quoted(stream),
                      quoted(decoded)));
      p.bytes += fs::file_size(stream);
      const std::vector<std::byte> back = read_file(decoded);
      if (back.size() != bytes.size())
        throw internal_error("{} decoded to {} bytes, {} expected", stream.string(), back.size(), bytes.size());
      for (size_t i = 0; i < back.size(); ++i) {
        const double d = double(uint8_t(back[i])) - double(uint8_t(bytes[i]));
        p.sse += d * d;
      }
    }
    return p;
  }

  double psnr(double sse) const { return pooled_psnr_db(sse, values_, 255.0); }

  // PSNR at exactly `target` bytes: the QPs whose sizes bracket it (bisection on QP, sizes fall
  // as QP rises), PSNR interpolated linearly in log bytes between them.
  json at_bytes(const VideoCodec& c, size_t target) {
    std::map<int, VideoPoint> tried;
    const auto at = [&](int qp) -> const VideoPoint& {
      if (!tried.count(qp)) tried[qp] = code(c, qp);
      return tried[qp];
    };
    int lo = c.qp_min, hi = c.qp_max;  // bytes(lo) ≥ bytes(hi)
    if (at(hi).bytes > target) return {{"codec", c.name}, {"reachable", false}, {"smallest_bytes", at(hi).bytes}};
    if (at(lo).bytes <= target) return point_json(c, at(lo), at(lo), target);
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      (at(mid).bytes > target ? lo : hi) = mid;
    }
    return point_json(c, at(lo), at(hi), target);
  }

 private:
  json point_json(const VideoCodec& c, const VideoPoint& above, const VideoPoint& below, size_t target) const {
    double db = psnr(below.sse);
    if (above.bytes != below.bytes) {
      const double t = (std::log(double(target)) - std::log(double(below.bytes))) /
                       (std::log(double(above.bytes)) - std::log(double(below.bytes)));
      db = psnr(below.sse) + t * (psnr(above.sse) - psnr(below.sse));
    }
    return {{"codec", c.name},
            {"reachable", true},
            {"psnr_db", db},
            {"bracket",
             {{{"qp", below.qp}, {"bytes", below.bytes}, {"psnr_db", psnr(below.sse)}},
              {{"qp", above.qp}, {"bytes", above.bytes}, {"psnr_db", psnr(above.sse)}}}}};
  }

  std::vector<std::vector<std::vector<uint8_t>>> blocks_;
  uint32_t width_, height_;
  fs::path dir_;
  double values_ = 0;
};

// Each aligned block's gold frames as 8-bit display frames, in zig-zag order: along dimension
// `fast` forth and back, stepping the others in between.
std::vector<std::vector<std::vector<uint8_t>>> zigzag_blocks(const ParameterSpace& space, const fs::path& work,
                                                             size_t fast, float gamma) {
  std::vector<std::vector<std::vector<uint8_t>>> blocks;
  for (size_t b = 0; b < space.block_count(); ++b) {
    const ParameterSpace::BlockRange range = space.block_range(b);
    std::vector<size_t> order;
    size_t outer = 1;
    for (size_t d = 0; d < range.count.size(); ++d)
      if (d != fast) outer *= size_t(range.count[d]);
    for (size_t k = 0; k < outer; ++k) {
      std::vector<int> index(range.first);
      size_t rest = k;
      for (size_t d = 0; d < range.count.size(); ++d)
        if (d != fast) {
          index[d] += int(rest % size_t(range.count[d]));
          rest /= size_t(range.count[d]);
        }
      for (int i = 0; i < range.count[fast]; ++i) {
        index[fast] = range.first[fast] + (k % 2 == 0 ? i : range.count[fast] - 1 - i);
        order.push_back(space.linear_index(index));
      }
    }
    auto& frames = blocks.emplace_back();
    for (size_t s : order)
      frames.push_back(
          codec::display_bytes(read_gold_layers(work / "samples" / std::to_string(s) / "gold.exr").combined, gamma));
  }
  return blocks;
}

double mse_from_psnr(double db) { return 255.0 * 255.0 / std::pow(10.0, db / 10.0); }

int bench(const BenchOptions& o, const cli::CommonOptions& common) {
  const fs::path compile = executable_directory() / "rayfold-compile";
  const std::string device = fmt::format(" --device {}{}", common.device, common.validation ? " --validation" : "");
  run(fmt::format("{}{} render {} --work {}{}", quoted(compile), device, quoted(o.space), quoted(o.work),
                  o.spp ? fmt::format(" --spp {}", o.spp) : ""));
  run(fmt::format("{}{} infer {} --work {} --no-baselines", quoted(compile), device, quoted(o.space), quoted(o.work)));

  struct Variant {
    std::string name, flags;
    bool main;  // at every ratio; the others only when variants are on
  };
  const std::vector<Variant> variants{{"dct", "", true},
                                      {"wavelet", "--codec wavelet", false},
                                      {"dct_uniform", "--uniform", false},
                                      {"dct_combined_layers", "--combine-layers", false}};
  json result = {{"benchmark", "encode"}, {"space", o.space.string()}, {"ratios", json::array()}};
  std::vector<std::string> columns{"ratio",           "bytes",           "Rayfold DCT",
                                   "Rayfold wavelet", "uniform pyramid", "combined layers"};
  if (o.video) {
    for (const VideoCodec& c : kVideoCodecs) columns.push_back(c.name);
    columns.push_back("Rayfold − best video");
  }
  std::string table = "|", rule = "|";
  for (const std::string& c : columns) {
    table += " " + c + " |";
    rule += " --- |";
  }
  table += "\n" + rule + "\n";

  ParameterSpace space = ParameterSpace::load(o.space);
  std::optional<VideoBaseline> video[2];
  if (o.video) {
    const uint32_t w = uint32_t(space.image().width), h = uint32_t(space.image().height);
    for (size_t fast = 0; fast < 2 && fast < space.dimensions().size(); ++fast)
      video[fast].emplace(zigzag_blocks(space, o.work, fast, 2.2f), w, h, o.work / fmt::format("video-{}", fast));
  }

  for (double ratio : o.ratios) {
    json entry = {{"ratio", ratio}};
    for (const Variant& v : variants) {
      if (!v.main && !o.variants) continue;
      const fs::path pack = o.work / fmt::format("content-{}-{}.rfpack", ratio, v.name);
      run(fmt::format("{}{} encode {} --work {} --ratio {} -o {} {}", quoted(compile), device, quoted(o.space),
                      quoted(o.work), ratio, quoted(pack), v.flags));
      const json encode = json::parse(read_text_file(o.work / "report.json")).at("encode");
      entry[v.name] = {{"psnr_db", encode.at("psnr_db")},
                       {"inferred_psnr_db", encode.at("inferred_psnr_db")},
                       {"inferred_rebuilt_mips_psnr_db", encode.at("inferred_rebuilt_mips_psnr_db")},
                       {"bytes", encode.at("bytes")},
                       {"achieved_ratio", encode.at("achieved_ratio")},
                       {"file_bytes", encode.at("file_bytes")},
                       {"images_dropped", encode.at("images_dropped")},
                       {"images", encode.at("images")},
                       {"seconds", encode.at("seconds")},
                       {"bytes_per", encode.at("bytes_per")}};
    }
    const double rayfold = entry["dct"]["psnr_db"];
    const size_t bytes = entry["dct"]["bytes"];
    std::string row = fmt::format("| {}:1 | {} | {:.2f} dB |", ratio, bytes, rayfold);
    for (const char* name : {"wavelet", "dct_uniform", "dct_combined_layers"})
      row += entry.contains(name) ? fmt::format(" {:.2f} dB |", entry[name]["psnr_db"].get<double>()) : " – |";
    if (entry.contains("dct_uniform"))
      entry["adaptive_mse_change"] = mse_from_psnr(rayfold) / mse_from_psnr(entry["dct_uniform"]["psnr_db"]) - 1.0;
    if (entry.contains("dct_combined_layers"))
      entry["separate_layers_mse_change"] =
          mse_from_psnr(rayfold) / mse_from_psnr(entry["dct_combined_layers"]["psnr_db"]) - 1.0;

    if (o.video) {
      double best = -INFINITY;
      json videos = json::array();
      for (const VideoCodec& c : kVideoCodecs) {
        // The better of the two zig-zag orders (either dimension fastest).
        json best_order;
        for (size_t fast = 0; fast < 2; ++fast) {
          if (!video[fast]) continue;
          json p;
          try {
            p = video[fast]->at_bytes(c, bytes);
          } catch (const Error& e) {  // e.g. SVT-AV1 refuses frames under 64 pixels high
            p = {{"codec", c.name}, {"reachable", false}, {"error", e.what()}, {"smallest_bytes", 0}};
          }
          p["fast_dimension"] = fast;
          if (best_order.is_null() ||
              (p["reachable"] && (!best_order["reachable"] || p["psnr_db"] > best_order["psnr_db"])))
            best_order = p;
        }
        videos.push_back(best_order);
        if (best_order["reachable"]) {
          best = std::max(best, best_order["psnr_db"].get<double>());
          row += fmt::format(" {:.2f} dB |", best_order["psnr_db"].get<double>());
        } else {
          row += best_order.contains("error") ? " failed |"
                                              : fmt::format(" ≥ {} B |", best_order["smallest_bytes"].get<size_t>());
        }
      }
      entry["video"] = videos;
      entry["best_video_psnr_db"] = best;
      entry["gain_over_best_video_db"] = rayfold - best;
      row += fmt::format(" {:+.2f} dB |", rayfold - best);
    }
    table += row + "\n";
    result["ratios"].push_back(entry);
  }
  const std::string summary = fmt::format("{}×{}, {} samples, PSNR of 8-bit frames vs. the gold frames\n\n",
                                          space.image().width, space.image().height, space.sample_count());
  write_text_file_atomic(o.out, result.dump(2) + "\n");
  write_text_file_atomic(fs::path(o.out).replace_extension(".md"), summary + table);
  fmt::print("{}{}", summary, table);
  return 0;
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-encode", [&] {
    CLI::App app{
        "Compression figures: PSNR of played frames vs. gold at target ratios, against video codecs at equal bytes.",
        "rayfold-bench-encode"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    BenchOptions o;
    bool no_video = false, no_variants = false;
    app.add_option("--space", o.space, "space.json")->required();
    app.add_option("--ratios", o.ratios, "Target ratios")->delimiter(',')->capture_default_str();
    app.add_option("--spp", o.spp, "Gold samples per pixel (default: the space's)");
    app.add_flag("--no-video", no_video, "Skip the video baselines (they need ffmpeg with libx265 and libsvtav1)");
    app.add_flag("--no-variants", no_variants, "Only the DCT codec with adaptive pyramids and separate layers");
    app.add_option("--work", o.work, "Work directory (reused between runs)")->capture_default_str();
    app.add_option("--out", o.out, "Result JSON (a .md beside it)")->capture_default_str();
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    o.video = !no_video;
    o.variants = !no_variants;
    return bench(o, common);
  });
}
