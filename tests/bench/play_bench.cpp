// rayfold-bench-play: playback speed of compiled content (docs/design.md, "The player"; thesis table 4.2).
// For each pack, a diagonal trajectory that visits a new parameter sample every frame, played
// from a cold cache several times: average and worst frame time, the per-stage split, and the
// ratio of the average to drawing the same frames with every texture decoded beforehand. The
// first frame of a run decodes every object's whole pyramid and is reported apart ("startup");
// worst/average is over the frames after it, which is where block crossings show — compare a
// pack compiled with staggered block origins to one with "stagger": false.
//
//   rayfold-bench-play --pack full=a.rfpack --pack decimated=b.rfpack [--size 640x480] [--runs 5]
//                      [--out DIR]   (DIR/play.json, DIR/play.md)

#include <algorithm>
#include <memory>
#include <numeric>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/program.h"
#include "player/headless.h"
#include "player/player.h"

namespace rayfold {
namespace {

using nlohmann::json;
using player::FrameStats;

struct Summary {
  double avg_ms = 0, worst_ms = 0, max_ms = 0, median_ms = 0, startup_ms = 0;
  double entropy_ms = 0, gpu_decode_ms = 0, additions_ms = 0, draw_ms = 0;
  double images_decoded = 0;  // per frame
  size_t frames = 0;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// runs[r][i]: frame i of run r. Frame 0 (a cold start) is the startup, reported apart; the worst
// frame is the one slowest in the median over runs, so a single scheduling hiccup of the host
// does not pass for a block crossing (max_ms keeps the single slowest frame).
Summary summarize(const std::vector<std::vector<FrameStats>>& runs) {
  Summary s;
  std::vector<double> all, startup;
  for (const auto& run : runs)
    for (size_t i = 0; i < run.size(); ++i) {
      if (i == 0) {
        startup.push_back(run[i].total_ms);
        continue;
      }
      const FrameStats& f = run[i];
      all.push_back(f.total_ms);
      s.entropy_ms += f.entropy_decode_ms;
      s.gpu_decode_ms += f.gpu_decode_ms;
      s.additions_ms += f.additions_ms;
      s.draw_ms += f.draw_ms;
      s.images_decoded += f.images_decoded;
    }
  s.frames = all.size();
  const double n = double(std::max<size_t>(1, all.size()));
  s.avg_ms = std::accumulate(all.begin(), all.end(), 0.0) / n;
  s.max_ms = all.empty() ? 0 : *std::max_element(all.begin(), all.end());
  s.median_ms = median(all);
  s.startup_ms = median(startup);
  for (size_t i = 1; !runs.empty() && i < runs[0].size(); ++i) {
    std::vector<double> frame;
    for (const auto& run : runs) frame.push_back(run[i].total_ms);
    s.worst_ms = std::max(s.worst_ms, median(frame));
  }
  for (double* v : {&s.entropy_ms, &s.gpu_decode_ms, &s.additions_ms, &s.draw_ms, &s.images_decoded}) *v /= n;
  return s;
}

json to_json(const Summary& s) {
  return {{"frames", s.frames},
          {"avg_ms", s.avg_ms},
          {"median_ms", s.median_ms},
          {"worst_ms", s.worst_ms},
          {"max_ms", s.max_ms},
          {"startup_ms", s.startup_ms},
          {"worst_over_avg", s.worst_ms / s.avg_ms},
          {"fps_avg", 1000.0 / s.avg_ms},
          {"fps_worst", 1000.0 / s.worst_ms},
          {"stages",
           {{"entropy_decode_ms", s.entropy_ms},
            {"gpu_decode_ms", s.gpu_decode_ms},
            {"additions_ms", s.additions_ms},
            {"draw_ms", s.draw_ms}}},
          {"images_decoded_per_frame", s.images_decoded}};
}

// One pack's trajectory, played cold and pre-decoded once per round; the rounds interleave the
// packs so that a slow spell of the host falls on all of them alike.
class PackBench {
 public:
  PackBench(std::string label, const std::string& path, const player::PlayerSettings& settings)
      : label_(std::move(label)), path_(path), content_(player::PlaybackContent::open(path)), settings_(settings) {
    const std::vector<uint32_t>& samples = content_.pack.info().samples;
    points_ = player::diagonal_trajectory(samples, *std::max_element(samples.begin(), samples.end()));
    std::set<uint32_t> seen;
    for (const auto& b : content_.pack.info().blocks)
      if (seen.insert(b.object).second) texels_ += b.chart.width * b.chart.height;
  }

  void run_round(gpu::Context& context) {
    {
      player::Player player(context, content_, settings_);  // a cold cache every round
      auto& frames = played_.emplace_back();
      for (size_t i = 0; i < points_.size(); ++i)
        frames.push_back(player.render(points_[i], i + 1 < points_.size() ? &points_[i + 1] : nullptr));
    }
    // The same frames with every texture decoded first: drawing alone.
    player::Player player(context, content_, settings_);
    player.predecode(points_);
    auto& frames = predecoded_.emplace_back();
    for (const auto& point : points_) frames.push_back(player.render(point));
  }

  const std::string& label() const { return label_; }
  const std::string& path() const { return path_; }
  uint64_t file_bytes() const { return content_.pack.file_size(); }
  uint64_t texels() const { return texels_; }  // level-0 texels of one sample's textures, summed over objects
  Summary played() const { return summarize(played_); }
  Summary predecoded() const { return summarize(predecoded_); }

 private:
  std::string label_, path_;
  player::PlaybackContent content_;
  player::PlayerSettings settings_;
  std::vector<player::ParameterPoint> points_;
  uint64_t texels_ = 0;
  std::vector<std::vector<FrameStats>> played_, predecoded_;
};

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-play", [&] {
    CLI::App app{
        "Playback speed of compiled content: diagonal trajectories from a cold cache, vs. pre-decoded drawing.",
        "rayfold-bench-play"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    std::vector<std::string> packs;
    std::string size = "640x480", out;
    int runs = 5;
    app.add_option("--pack", packs, "LABEL=PATH of a compiled .rfpack (repeatable)")->required();
    app.add_option("--size", size, "Display size");
    app.add_option("--runs", runs, "Cold-cache runs of the trajectory per pack")->check(CLI::Range(1, 100));
    app.add_option("--out", out, "Directory for play.json and play.md");
    int supersampling = 0;
    app.add_option("--supersampling", supersampling, "Raster samples per pixel and axis (0: the space's)");
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    const auto [width, height] = cli::parse_size(size);
    gpu::ContextOptions device;
    device.device = gpu::parse_device_preference(common.device);
    device.validation = common.validation;
    gpu::Context context(device);

    player::PlayerSettings settings;
    settings.width = width;
    settings.height = height;
    settings.supersampling = supersampling;
    std::vector<std::unique_ptr<PackBench>> benches;
    for (const std::string& p : packs) {
      const size_t eq = p.find('=');
      if (eq == std::string::npos || eq == 0) throw usage_error("--pack {}: expected LABEL=PATH", p);
      benches.push_back(std::make_unique<PackBench>(p.substr(0, eq), p.substr(eq + 1), settings));
    }
    for (int r = 0; r < runs; ++r)
      for (auto& bench : benches) bench->run_round(context);

    std::string table = fmt::format(
        "Playback on {} at {}x{} ({}), diagonal trajectory (a new sample every frame), {} cold-cache run(s) per pack.\n"
        "Times in ms per frame over the frames after the first; startup = the first frame (every pyramid decoded); "
        "worst = the\n"
        "slowest frame by its median over the runs (in parentheses the single slowest frame of any run).\n\n"
        "| pack | texels/sample | avg | worst (max) | worst/avg | startup | entropy | GPU decode | additions | draw | "
        "images/frame | pre-decoded avg | avg / pre-decoded | fps avg (worst) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        context.info().name, width, height,
        supersampling ? fmt::format("{}x{} raster samples per pixel", supersampling, supersampling)
                      : "the space's supersampling",
        runs);
    json j = {{"benchmark", "play"}, {"device", context.info().name},  {"width", width},        {"height", height},
              {"runs", runs},        {"supersampling", supersampling}, {"packs", json::array()}};
    for (const auto& bench : benches) {
      const Summary s = bench->played(), pre = bench->predecoded();
      table += fmt::format(
          "| {} | {} | {:.1f} | {:.1f} ({:.1f}) | {:.2f} | {:.0f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | "
          "{:.1f} | {:.2f} | {:.1f} ({:.1f}) |\n",
          bench->label(), bench->texels(), s.avg_ms, s.worst_ms, s.max_ms, s.worst_ms / s.avg_ms, s.startup_ms,
          s.entropy_ms, s.gpu_decode_ms, s.additions_ms, s.draw_ms, s.images_decoded, pre.avg_ms, s.avg_ms / pre.avg_ms,
          1000.0 / s.avg_ms, 1000.0 / s.worst_ms);
      j["packs"].push_back({{"label", bench->label()},
                            {"pack", bench->path()},
                            {"file_bytes", bench->file_bytes()},
                            {"texels_per_sample", bench->texels()},
                            {"played", to_json(s)},
                            {"predecoded", to_json(pre)},
                            {"avg_over_predecoded", s.avg_ms / pre.avg_ms}});
    }
    fmt::print("{}", table);
    if (!out.empty()) {
      std::filesystem::create_directories(out);
      write_text_file_atomic(std::filesystem::path(out) / "play.json", j.dump(2) + "\n");
      write_text_file_atomic(std::filesystem::path(out) / "play.md", table);
    }
    return 0;
  });
}
