#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/report.h"
#include "compiler/stages.h"
#include "compiler/work_dir.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/hash.h"
#include "engine/core/log.h"
#include "engine/core/progress.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_renderer.h"

namespace rayfold::compiler {
namespace fs = std::filesystem;
namespace {

// Everything that decides a sample's gold image: the scene file, the pose the space gives it,
// and the renderer settings. Thread count is left out: it does not change the bits. The tag
// changes with what the same file renders to (2: glTF light units divided by 683 lm/W; 3: film
// strata in a permuted order, rough glass, shadows through smooth glass; 5: reflectors' layers).
Hash128 gold_key(const Hash128& scene_file, const Scene& posed, int camera, size_t sample,
                 const GoldRenderSettings& s) {
  Hasher h;
  h.add("rayfold-gold-5").add(scene_file.hex()).add(static_cast<int64_t>(camera)).add(static_cast<int64_t>(sample));
  for (const Node& node : posed.nodes) h.add(std::as_bytes(std::span(&node.world, 1)));
  h.add(int64_t{s.width}).add(int64_t{s.height}).add(int64_t{s.samples_per_pixel}).add(int64_t{s.max_bounces});
  h.add(int64_t{s.roulette_after}).add(static_cast<int64_t>(s.seed));
  h.add(double{s.filter.sigma()}).add(double{s.filter.radius()});
  h.add(double{s.clamp_direct}).add(double{s.clamp_indirect}).add(double{s.noise_threshold});
  h.add(int64_t{s.noise_threshold > 0.0f ? s.min_samples : 0});
  h.add(static_cast<int64_t>(s.reflectors.size()));
  for (const ReflectorSettings& r : s.reflectors) {
    h.add(int64_t{r.object}).add(static_cast<int64_t>(r.near.size()));
    for (int near : r.near) h.add(int64_t{near});
  }
  return h.finish();
}

// A test-only knob: with RAYFOLD_TEST_STOP_AFTER_SAMPLES=N the process stops itself (SIGSTOP)
// right after the N-th sample it renders is complete (gold layers and key written), so that
// tests/cli/render_test.cpp can SIGKILL it at a known point instead of racing the clock. 0 (the
// default, unset) never stops.
size_t test_stop_after_samples() {
  const char* env = std::getenv("RAYFOLD_TEST_STOP_AFTER_SAMPLES");
  return env ? static_cast<size_t>(std::strtoull(env, nullptr, 10)) : 0;
}

}  // namespace

int run_render(const RenderOptions& options) {
  ParameterSpace space = ParameterSpace::load(options.space_file);
  Scene scene = space.load_scene();
  // Checked before anything is written, so a bad list leaves the work directory untouched.
  const std::vector<size_t> samples =
      options.samples.empty() ? parse_sample_list(fmt::format("0-{}", space.sample_count() - 1), space.sample_count())
                              : parse_sample_list(options.samples, space.sample_count());
  const Hash128 scene_hash = hash_bytes(read_file(space.scene_path()));
  const Camera& camera = scene.cameras.at(static_cast<size_t>(space.camera_index()));

  GoldRenderSettings settings;
  settings.width = space.image().width;
  settings.height = space.image().height;
  settings.samples_per_pixel = options.spp.value_or(space.samples_per_pixel());
  settings.threads = options.threads;
  const RenderQuality& quality = space.render_quality();
  settings.clamp_direct = static_cast<float>(quality.clamp_direct);
  settings.clamp_indirect = static_cast<float>(quality.clamp_indirect);
  settings.noise_threshold = static_cast<float>(quality.noise_threshold);
  settings.min_samples = std::min(quality.min_samples, settings.samples_per_pixel);
  for (const EnvironmentMapObject& e : space.environment_maps())
    settings.reflectors.push_back(ReflectorSettings{.object = e.index, .near = e.near_indices});

  ProgressBar progress("render", samples.size(), "samples");
  GoldRenderStats total;
  size_t rendered = 0, skipped = 0;
  const size_t stop_after = test_stop_after_samples();
  for (size_t sample : samples) {
    space.apply(scene, sample);
    settings.seed = sample;
    const Hash128 key = gold_key(scene_hash, scene, space.camera_index(), sample, settings);
    const SamplePaths paths = sample_paths(options.work_dir, sample);
    if (is_up_to_date(paths.gold, paths.gold_key, key)) {
      ++skipped;
      progress.advance();
      continue;
    }
    GoldRenderStats stats;
    GoldLayers layers = render_gold(scene, camera, settings, &stats);
    layers.attributes["key"] = key.hex();
    layers.attributes["sample"] = std::to_string(sample);
    write_gold_layers(paths.gold, layers);
    // The key goes last: a run killed between the two writes re-renders this sample.
    write_text_file_atomic(paths.gold_key, key.hex() + "\n");
    log::debug("sample {}: {:.1f} Mrays in {:.2f} s", sample, stats.total_rays() * 1e-6, stats.seconds);
    total.primary_rays += stats.primary_rays;
    total.secondary_rays += stats.secondary_rays;
    total.shadow_rays += stats.shadow_rays;
    total.camera_samples += stats.camera_samples;
    total.noise_mean += stats.noise_mean;
    total.noise_p99 = std::max(total.noise_p99, stats.noise_p99);
    total.seconds += stats.seconds;
    total.threads = stats.threads;
    ++rendered;
    if (rendered == stop_after) std::raise(SIGSTOP);
    progress.set_detail(fmt::format("{:.1f} Mrays/s", total.total_rays() * 1e-6 / std::max(total.seconds, 1e-9)));
    progress.advance();
  }
  progress.finish();
  if (skipped) log::info("render: {} sample{} already up to date, skipped", skipped, skipped == 1 ? "" : "s");

  const double per_sample = rendered ? total.seconds / static_cast<double>(rendered) : 0.0;
  const double per_core =
      total.seconds > 0 ? static_cast<double>(total.total_rays()) / total.seconds / total.threads : 0.0;
  nlohmann::json section = {
      {"samples", samples.size()},
      {"rendered", rendered},
      {"skipped", skipped},
      {"width", settings.width},
      {"height", settings.height},
      {"samples_per_pixel", settings.samples_per_pixel},
      {"clamp_direct", settings.clamp_direct},
      {"clamp_indirect", settings.clamp_indirect},
      {"noise_threshold", settings.noise_threshold},
      {"min_samples", settings.noise_threshold > 0.0f ? settings.min_samples : settings.samples_per_pixel},
      // Camera samples a pixel took on average, and the per-pixel error estimate (what
      // noise_threshold bounds): its mean over the rendered samples' pixels, and the largest of
      // their 99th percentiles.
      {"camera_samples_per_pixel",
       rendered ? double(total.camera_samples) / (double(rendered) * settings.width * settings.height) : 0.0},
      {"noise_mean", rendered ? total.noise_mean / double(rendered) : 0.0},
      {"noise_p99", total.noise_p99},
      {"threads", total.threads},
      {"seconds_per_sample", per_sample},
      {"rays", {{"primary", total.primary_rays}, {"secondary", total.secondary_rays}, {"shadow", total.shadow_rays}}},
      {"rays_per_second_per_core", per_core}};
  // A run that only skipped keeps the timing of the run that did the work.
  if (rendered == 0) {
    const nlohmann::json previous = read_report(options.work_dir);
    if (previous.contains("render")) section = previous["render"];
    section["skipped"] = skipped;
    section["rendered"] = 0;
  }
  update_report(options.work_dir, "render", section);
  return 0;
}

}  // namespace rayfold::compiler
