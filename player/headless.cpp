#include "player/headless.h"

#include <algorithm>
#include <numeric>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/image/exr.h"
#include "engine/image/png.h"

namespace rayfold::player {
namespace {

using nlohmann::json;

json stage_json(const FrameStats& s) {
  return {{"entropy_decode_ms", s.entropy_decode_ms},
          {"gpu_decode_ms", s.gpu_decode_ms},
          {"additions_ms", s.additions_ms},
          {"draw_ms", s.draw_ms}};
}

// 8-bit RGB rows as an Image of exact k/255 values, which write_png stores unchanged.
Image rgb8_image(const std::vector<uint8_t>& rgb, uint32_t width, uint32_t height) {
  Image image{int(width), int(height)};
  for (size_t p = 0; p < image.pixel_count(); ++p)
    image.pixels()[p] = glm::vec4(rgb[p * 3] / 255.0f, rgb[p * 3 + 1] / 255.0f, rgb[p * 3 + 2] / 255.0f, 1.0f);
  return image;
}

}  // namespace

std::vector<ParameterPoint> trajectory_points(const HeadlessOptions& options, std::span<const uint32_t> samples) {
  if (options.trajectory == "diagonal") {
    const size_t frames = options.frames ? options.frames : *std::max_element(samples.begin(), samples.end());
    return diagonal_trajectory(samples, frames);
  }
  return load_trajectory(options.trajectory, samples, options.frames);
}

int play_headless(const PlaybackContent& content, const gpu::ContextOptions& device, const PlayerSettings& settings,
                  const HeadlessOptions& options) {
  const std::vector<ParameterPoint> points = trajectory_points(options, content.pack.info().samples);
  gpu::Context context(device);
  Player player(context, content, settings);  // refuses sizes beyond the device before any output
  std::filesystem::create_directories(options.out);
  if (options.predecoded) player.predecode(points);

  std::vector<FrameStats> stats;
  json per_frame = json::array();
  for (size_t i = 0; i < points.size(); ++i) {
    const FrameStats s = player.render(points[i], i + 1 < points.size() ? &points[i + 1] : nullptr);
    stats.push_back(s);
    if (options.write_frames) {
      write_png(options.out / fmt::format("frame-{:04}.png", i),
                rgb8_image(player.read_rgb8(), player.width(), player.height()), PngEncoding::Linear);
      if (options.exr) write_exr_rgba(options.out / fmt::format("frame-{:04}.exr", i), player.read_linear());
    }
    json f = {{"frame", i},
              {"point", points[i]},
              {"sample", s.sample},
              {"ms", s.total_ms},
              {"stages", stage_json(s)},
              {"images_decoded", s.images_decoded},
              {"images_reused", s.images_reused}};
    per_frame.push_back(std::move(f));
    log::debug("frame {}: {:.2f} ms, {} images decoded", i, s.total_ms, s.images_decoded);
  }

  std::vector<double> ms;
  FrameStats mean;
  for (const FrameStats& s : stats) {
    ms.push_back(s.total_ms);
    mean.entropy_decode_ms += s.entropy_decode_ms / double(stats.size());
    mean.gpu_decode_ms += s.gpu_decode_ms / double(stats.size());
    mean.additions_ms += s.additions_ms / double(stats.size());
    mean.draw_ms += s.draw_ms / double(stats.size());
  }
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const size_t n = sorted.size();
  const double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  const CacheCounters& cache = player.cache().counters();
  const json timing = {{"pack", content.pack.path().string()},
                       {"device", context.info().name},
                       {"width", player.width()},
                       {"height", player.height()},
                       {"frames", n},
                       {"predecoded", options.predecoded},
                       {"blend", settings.blend},
                       {"avg_ms", std::accumulate(ms.begin(), ms.end(), 0.0) / double(n)},
                       {"median_ms", median},
                       {"worst_ms", sorted.back()},
                       {"stages", stage_json(mean)},
                       {"cache",
                        {{"decodes", cache.decodes},
                         {"hits", cache.hits},
                         {"expired", cache.expired},
                         {"evicted", cache.evicted},
                         {"peak_bytes", cache.peak_bytes},
                         {"lifetime_frames", settings.cache.lifetime_frames},
                         {"lifetime_growth", settings.cache.lifetime_growth},
                         {"memory_bound", settings.cache.memory_bound}}},
                       {"per_frame", per_frame}};
  write_text_file_atomic(options.out / "timing.json", timing.dump(2) + "\n");
  log::info("played {} frames: {:.2f} ms average, {:.2f} ms worst; frames and timing.json in {}", n,
            timing["avg_ms"].get<double>(), sorted.back(), options.out.string());
  if (context.validation_log()) context.validation_log()->require_empty();
  return 0;
}

}  // namespace rayfold::player
