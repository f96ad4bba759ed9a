// rayfold-bench-play: playback speed of compiled content (DESIGN.md section 11; thesis table 4.2).
// For each pack, a diagonal trajectory that visits a new parameter sample every frame, played
// from a cold cache several times: average and worst frame time, the per-stage split, and the
// ratio of the average to drawing the same frames with every texture decoded beforehand. The
// first frame of a run decodes every object's whole pyramid and is reported apart ("startup");
// worst/average is over the frames after it, which is where block crossings show — compare a
// pack compiled with staggered block origins to one with "stagger": false.
//
//   rayfold-bench-play --pack full=a.rfpack --pack decimated=b.rfpack [--size 640x480] [--runs 3]
//                      [--out DIR]   (DIR/play.json, DIR/play.md)

#include <algorithm>
#include <numeric>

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
  double avg_ms = 0, worst_ms = 0, median_ms = 0, startup_ms = 0;
  double entropy_ms = 0, gpu_decode_ms = 0, additions_ms = 0, draw_ms = 0;
  double images_decoded = 0;  // per frame
  size_t frames = 0;
};

Summary summarize(const std::vector<FrameStats>& steady, const std::vector<double>& startup) {
  Summary s;
  s.frames = steady.size();
  std::vector<double> ms;
  for (const FrameStats& f : steady) {
    ms.push_back(f.total_ms);
    s.entropy_ms += f.entropy_decode_ms;
    s.gpu_decode_ms += f.gpu_decode_ms;
    s.additions_ms += f.additions_ms;
    s.draw_ms += f.draw_ms;
    s.images_decoded += f.images_decoded;
  }
  const double n = double(std::max<size_t>(1, steady.size()));
  s.avg_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / n;
  s.worst_ms = ms.empty() ? 0 : *std::max_element(ms.begin(), ms.end());
  std::sort(ms.begin(), ms.end());
  s.median_ms = ms.empty() ? 0 : ms[ms.size() / 2];
  s.startup_ms = startup.empty() ? 0 : std::accumulate(startup.begin(), startup.end(), 0.0) / double(startup.size());
  for (double* v : {&s.entropy_ms, &s.gpu_decode_ms, &s.additions_ms, &s.draw_ms, &s.images_decoded}) *v /= n;
  return s;
}

json to_json(const Summary& s) {
  return {{"frames", s.frames},          {"avg_ms", s.avg_ms},         {"median_ms", s.median_ms},
          {"worst_ms", s.worst_ms},      {"startup_ms", s.startup_ms}, {"worst_over_avg", s.worst_ms / s.avg_ms},
          {"fps_avg", 1000.0 / s.avg_ms}, {"fps_worst", 1000.0 / s.worst_ms},
          {"stages", {{"entropy_decode_ms", s.entropy_ms}, {"gpu_decode_ms", s.gpu_decode_ms},
                      {"additions_ms", s.additions_ms}, {"draw_ms", s.draw_ms}}},
          {"images_decoded_per_frame", s.images_decoded}};
}

struct PackRun {
  std::string label;
  std::string path;
  Summary played, predecoded;
  uint64_t file_bytes = 0;
  uint32_t texels = 0;  // level-0 texels of one sample's textures, summed over objects
};

PackRun bench_pack(gpu::Context& context, const std::string& label, const std::string& path, uint32_t width, uint32_t height,
                   int runs, int supersampling) {
  const player::PlaybackContent content = player::PlaybackContent::open(path);
  player::PlayerSettings settings;
  settings.width = width;
  settings.height = height;
  settings.supersampling = supersampling;
  const std::vector<uint32_t>& samples = content.pack.info().samples;
  const auto points = player::diagonal_trajectory(samples, *std::max_element(samples.begin(), samples.end()));
  PackRun run{label, path, {}, {}, content.pack.file_size(), 0};
  std::set<uint32_t> seen;
  for (const auto& b : content.pack.info().blocks)
    if (seen.insert(b.object).second) run.texels += b.chart.width * b.chart.height;

  std::vector<FrameStats> steady;
  std::vector<double> startup;
  for (int r = 0; r < runs; ++r) {
    player::Player player(context, content, settings);  // a cold cache every run
    for (size_t i = 0; i < points.size(); ++i) {
      const FrameStats s = player.render(points[i], i + 1 < points.size() ? &points[i + 1] : nullptr);
      if (i == 0) startup.push_back(s.total_ms);
      else steady.push_back(s);
    }
  }
  run.played = summarize(steady, startup);

  // The same frames with every texture decoded first: drawing alone.
  std::vector<FrameStats> drawn;
  for (int r = 0; r < runs; ++r) {
    player::Player player(context, content, settings);
    player.predecode(points);
    for (size_t i = 0; i < points.size(); ++i) {
      const FrameStats s = player.render(points[i]);
      if (i > 0) drawn.push_back(s);
    }
  }
  run.predecoded = summarize(drawn, {});
  return run;
}

std::pair<uint32_t, uint32_t> parse_size(const std::string& text) {
  unsigned w = 0, h = 0;
  if (std::sscanf(text.c_str(), "%ux%u", &w, &h) != 2 || !w || !h) throw usage_error("--size {}: expected WIDTHxHEIGHT", text);
  return {w, h};
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-play", [&] {
    CLI::App app{"Playback speed of compiled content: diagonal trajectories from a cold cache, vs. pre-decoded drawing.",
                 "rayfold-bench-play"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    std::vector<std::string> packs;
    std::string size = "640x480", out;
    int runs = 3;
    app.add_option("--pack", packs, "LABEL=PATH of a compiled .rfpack (repeatable)")->required();
    app.add_option("--size", size, "Display size");
    app.add_option("--runs", runs, "Cold-cache runs of the trajectory per pack")->check(CLI::Range(1, 100));
    app.add_option("--out", out, "Directory for play.json and play.md");
    int supersampling = 0;
    app.add_option("--supersampling", supersampling, "Raster samples per pixel and axis (0: the space's)");
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    const auto [width, height] = parse_size(size);
    gpu::ContextOptions device;
    device.device = gpu::parse_device_preference(common.device);
    device.validation = common.validation;
    gpu::Context context(device);

    std::vector<PackRun> results;
    for (const std::string& p : packs) {
      const size_t eq = p.find('=');
      if (eq == std::string::npos || eq == 0) throw usage_error("--pack {}: expected LABEL=PATH", p);
      results.push_back(bench_pack(context, p.substr(0, eq), p.substr(eq + 1), width, height, runs, supersampling));
    }

    std::string table = fmt::format(
        "Playback on {} at {}x{} ({}), diagonal trajectory (a new sample every frame), {} cold-cache run(s) per pack.\n"
        "Times in ms per frame over the frames after the first; startup = the first frame (every pyramid decoded).\n\n"
        "| pack | texels/sample | avg | worst | worst/avg | startup | entropy | GPU decode | additions | draw | "
        "images/frame | pre-decoded avg | avg / pre-decoded | fps avg (worst) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        context.info().name, width, height,
        supersampling ? fmt::format("{}x{} raster samples per pixel", supersampling, supersampling) : "the space's supersampling", runs);
    json j = {{"benchmark", "play"}, {"device", context.info().name}, {"width", width}, {"height", height}, {"runs", runs}, {"supersampling", supersampling},
              {"packs", json::array()}};
    for (const PackRun& r : results) {
      const Summary& s = r.played;
      table += fmt::format("| {} | {} | {:.1f} | {:.1f} | {:.2f} | {:.0f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {:.2f} | {:.1f} ({:.1f}) |\n",
                           r.label, r.texels, s.avg_ms, s.worst_ms, s.worst_ms / s.avg_ms, s.startup_ms, s.entropy_ms,
                           s.gpu_decode_ms, s.additions_ms, s.draw_ms, s.images_decoded, r.predecoded.avg_ms,
                           s.avg_ms / r.predecoded.avg_ms, 1000.0 / s.avg_ms, 1000.0 / s.worst_ms);
      j["packs"].push_back({{"label", r.label}, {"pack", r.path}, {"file_bytes", r.file_bytes}, {"texels_per_sample", r.texels},
                            {"played", to_json(r.played)}, {"predecoded", to_json(r.predecoded)},
                            {"avg_over_predecoded", s.avg_ms / r.predecoded.avg_ms}});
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
