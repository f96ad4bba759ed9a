// rayfold-bench-trace: the gold renderer's speed next to Embree's bare primary-ray speed on the
// same scene, and its noise at the chosen sample count (docs/design.md, "Figures"; not a test).
//
//   rays/s/core, renderer   (primary + secondary + shadow rays) / seconds / threads of one
//                           render_gold call, BVH build and layer assembly included
//   rays/s/core, bare loop  rtcIntersect1 over the same primary rays (same camera, same film
//                           positions, same per-pixel sample count), no shading, same threads
//   rays per CPU second     the same counts over the process's CPU time in each phase: on a
//                           machine shared with other work, wall-clock per-core rates understate
//                           both sides, CPU time does not
//   noise                   two extra renders at a reduced sample count s' with other seeds;
//                           per pixel, Var ≈ (c₁ − c₂)²/2 of the grey combined value, scaled to
//                           the chosen count s by s'/s (variance ∝ 1/samples). Reported as the
//                           RMS per-pixel standard error and the standard error of the image mean.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/program.h"
#include "engine/core/thread_pool.h"
#include "engine/image/color.h"
#include "engine/image/exr.h"
#include "engine/image/metrics.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/camera.h"
#include "engine/trace/embree_scene.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/sampling.h"

namespace rayfold {
namespace {

struct Options {
  int width = 640;
  int height = 480;
  int spp = 64;
  size_t sample = 0;
  std::string space = "assets/demo/space.json";
  std::string out = "bench-results/trace.json";
  unsigned threads = 0;
  std::optional<uint64_t> seed;  // default: the sample index, as render seeds it
  int reference_spp = 0;  // > 0: also the display-frame PSNR against a render at this count
  // The reference's combined image: read from here if it exists, else rendered and written here.
  std::string reference_exr;
  float reference_clamp_indirect = 0.0f;  // the reference's indirect clamp: 0, unbiased
  // Another renderer's frame of the same view (a linear RGBA EXR, e.g. scripts/cycles-render.py):
  // per-channel frame means side by side and the display-frame PSNR between the two.
  std::string compare_exr;
  GoldRenderSettings quality;  // the clamps, adaptive sampling, light sampling, glass shadows
};

struct BareResult {
  uint64_t rays = 0;
  uint64_t hits = 0;
  double seconds = 0.0;
  double cpu_seconds = 0.0;
};

// CPU time of the whole process (every thread), for rates that ignore other processes' load.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The renderer's primary rays, traced one by one with rtcIntersect1 and nothing else.
BareResult bare_primary_loop(const Scene& scene, const Camera& camera, const GoldRenderSettings& settings,
                             ThreadPool& pool) {
  const EmbreeDevice device(pool.size());
  const EmbreeScene geometry(device, scene);
  const PinholeCamera pinhole(scene, camera, settings.width, settings.height);
  const auto samples = static_cast<uint32_t>(settings.samples_per_pixel);
  constexpr int kTile = 16;
  const int tiles_x = (settings.width + kTile - 1) / kTile, tiles_y = (settings.height + kTile - 1) / kTile;
  std::atomic<uint64_t> rays{0}, hits{0};
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = process_cpu_seconds();
  pool.parallel_for(0, static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y), [&](size_t tile) {
    const int x0 = static_cast<int>(tile % static_cast<size_t>(tiles_x)) * kTile;
    const int y0 = static_cast<int>(tile / static_cast<size_t>(tiles_x)) * kTile;
    uint64_t local_rays = 0, local_hits = 0;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int y = y0; y < std::min(settings.height, y0 + kTile); ++y)
      for (int x = x0; x < std::min(settings.width, x0 + kTile); ++x)
        for (uint32_t s = 0; s < samples; ++s) {
          const PathSample u(hash_sample(settings.seed, static_cast<uint32_t>(x), static_cast<uint32_t>(y), ~0u), s);
          const Ray ray = pinhole.ray(film_position(settings.filter, x, y, u.first()));
          RTCRayHit rh = embree_ray_hit(ray);
          rtcIntersect1(geometry.handle(), &context, &rh);
          ++local_rays;
          local_hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
    rays += local_rays;
    hits += local_hits;
  });
  BareResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_seconds = process_cpu_seconds() - cpu_start;
  r.rays = rays;
  r.hits = hits;
  return r;
}

struct Noise {
  int reduced_spp = 0;
  double pixel_rms_standard_error = 0.0;
  double mean_pixel_standard_error = 0.0;
  double mean_pixel = 0.0;
};

double grey(const glm::vec4& c) { return (double(c.r) + double(c.g) + double(c.b)) / 3.0; }

Noise estimate_noise(const Scene& scene, const Camera& camera, GoldRenderSettings settings, int full_spp) {
  Noise n;
  // A sixteenth of the samples (at least one): cheap, and still a sample of the same noise.
  settings.samples_per_pixel = std::max(1, full_spp / 16);
  n.reduced_spp = settings.samples_per_pixel;
  settings.seed += 1000003;
  const GoldLayers a = render_gold(scene, camera, settings);
  settings.seed += 1000003;
  const GoldLayers b = render_gold(scene, camera, settings);
  double variance_sum = 0.0, mean_sum = 0.0;
  const size_t pixels = a.combined.pixel_count();
  for (size_t i = 0; i < pixels; ++i) {
    const double ca = grey(a.combined.pixels()[i]), cb = grey(b.combined.pixels()[i]);
    variance_sum += 0.5 * (ca - cb) * (ca - cb);
    mean_sum += 0.5 * (ca + cb);
  }
  const double scale = static_cast<double>(n.reduced_spp) / static_cast<double>(full_spp);
  const double mean_variance = variance_sum / static_cast<double>(pixels) * scale;  // per pixel, at full spp
  n.pixel_rms_standard_error = std::sqrt(mean_variance);
  n.mean_pixel_standard_error = std::sqrt(mean_variance / static_cast<double>(pixels));
  n.mean_pixel = mean_sum / static_cast<double>(pixels);
  return n;
}

// How far the render is from converged: its display frame (x^(1/2.2), clamped, 8-bit — what
// the report compares played frames with) against that of a render at many more samples with
// another seed, and its brightest pixel against the mean (fireflies).
struct Convergence {
  int reference_spp = 0;
  double reference_seconds = 0.0;
  double display_psnr_db = 0.0;
  double max_pixel_over_mean = 0.0;
};

std::vector<uint8_t> display_frame(const Image& image) {
  std::vector<uint8_t> out;
  out.reserve(image.pixel_count() * 3);
  for (const glm::vec4& p : image.pixels())
    for (int c = 0; c < 3; ++c)
      out.push_back(uint8_t(std::lround(std::clamp(gamma_encode(std::max(p[c], 0.0f), 2.2f), 0.0f, 1.0f) * 255.0f)));
  return out;
}

// The brightest pixel (grey) where no emissive object is seen: the fireflies, not the lamps.
double brightest_off_emitters(const Scene& scene, const GoldLayers& layers) {
  double brightest = 0.0;
  for (size_t i = 0; i < layers.combined.pixel_count(); ++i) {
    bool emitter = false;
    for (size_t o = 0; o < scene.objects.size() && !emitter; ++o)
      emitter = scene.material_of(scene.objects[o]).is_emissive() && layers.objects[o].coverage.pixels()[i].r > 0.0f;
    if (!emitter) brightest = std::max(brightest, grey(layers.combined.pixels()[i]));
  }
  return brightest;
}

double display_psnr(const Image& a_image, const Image& b_image) {
  if (a_image.width() != b_image.width() || a_image.height() != b_image.height())
    throw bad_input("frames of {}x{} and {}x{} cannot be compared", a_image.width(), a_image.height(), b_image.width(),
                    b_image.height());
  const std::vector<uint8_t> a = display_frame(a_image), b = display_frame(b_image);
  double sse = 0.0;
  for (size_t i = 0; i < a.size(); ++i) sse += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return psnr_db(sse / double(a.size()), 255.0);
}

glm::dvec3 frame_mean(const Image& image) {
  glm::dvec3 sum(0.0);
  for (const glm::vec4& p : image.pixels()) sum += glm::dvec3(p);
  return sum / double(image.pixel_count());
}

// The reference: every pixel at its full sample count, another seed, no direct clamp and the
// given indirect clamp (0: unbiased); it keeps the light-sampling and glass-shadow settings (the
// model the frames approximate).
Convergence converge(const Scene& scene, const Camera& camera, GoldRenderSettings settings, const GoldLayers& rendered,
                     int reference_spp, const std::string& reference_exr, float reference_clamp_indirect) {
  Convergence c;
  settings.samples_per_pixel = reference_spp;
  settings.clamp_direct = 0.0f;
  settings.clamp_indirect = reference_clamp_indirect;
  settings.noise_threshold = 0.0f;
  c.reference_spp = reference_spp;
  settings.seed += 7777777;
  Image reference;
  if (!reference_exr.empty() && std::filesystem::exists(reference_exr)) {
    reference = read_exr_rgba(reference_exr);
  } else {
    GoldRenderStats stats;
    reference = render_gold(scene, camera, settings, &stats).combined;
    c.reference_seconds = stats.seconds;
    if (!reference_exr.empty()) write_exr_rgba(reference_exr, reference);
  }
  c.display_psnr_db = display_psnr(rendered.combined, reference);
  double sum = 0.0, brightest = 0.0;
  for (const glm::vec4& p : rendered.combined.pixels()) sum += grey(p), brightest = std::max(brightest, grey(p));
  c.max_pixel_over_mean = brightest / std::max(sum / double(rendered.combined.pixel_count()), 1e-30);
  return c;
}

int run(const Options& options) {
  ParameterSpace space = ParameterSpace::load(options.space);
  Scene scene = space.load_scene();
  if (options.sample >= space.sample_count())
    throw usage_error("--sample {} is out of range: the space has {} samples", options.sample, space.sample_count());
  space.apply(scene, options.sample);
  const Camera& camera = scene.cameras.at(static_cast<size_t>(space.camera_index()));

  GoldRenderSettings settings = options.quality;
  settings.width = options.width;
  settings.height = options.height;
  settings.samples_per_pixel = options.spp;
  settings.threads = options.threads;
  settings.seed = options.seed.value_or(options.sample);

  GoldRenderStats stats;
  const double cpu_start = process_cpu_seconds();
  const GoldLayers rendered = render_gold(scene, camera, settings, &stats);
  const double renderer_cpu_seconds = process_cpu_seconds() - cpu_start;
  const double renderer_per_core = static_cast<double>(stats.total_rays()) / stats.seconds / stats.threads;
  const double renderer_per_cpu_second = static_cast<double>(stats.total_rays()) / renderer_cpu_seconds;

  ThreadPool pool(options.threads);
  const BareResult bare = bare_primary_loop(scene, camera, settings, pool);
  const double bare_per_core = static_cast<double>(bare.rays) / bare.seconds / pool.size();
  const double bare_per_cpu_second = static_cast<double>(bare.rays) / bare.cpu_seconds;

  const Noise noise = estimate_noise(scene, camera, settings, options.spp);
  const int spp = options.spp;
  std::optional<Convergence> convergence;
  if (options.reference_spp > 0)
    convergence = converge(scene, camera, settings, rendered, options.reference_spp, options.reference_exr,
                           options.reference_clamp_indirect);
  std::optional<Image> other;
  if (!options.compare_exr.empty()) other = read_exr_rgba(options.compare_exr);

  nlohmann::json report = {
      {"benchmark", "trace"},
      {"version", 1},
      {"space", options.space},
      {"sample", options.sample},
      {"width", options.width},
      {"height", options.height},
      {"samples_per_pixel", spp},
      {"threads", stats.threads},
      {"hardware_threads", std::thread::hardware_concurrency()},
      {"seconds_per_sample", stats.seconds},
      {"settings",
       {{"clamp_direct", settings.clamp_direct},
        {"clamp_indirect", settings.clamp_indirect},
        {"noise_threshold", settings.noise_threshold},
        {"min_samples", settings.min_samples},
        {"sample_emissive_meshes", settings.sample_emissive_meshes},
        {"shadows_through_glass", settings.shadows_through_glass}}},
      {"camera_samples_per_pixel", double(stats.camera_samples) / (double(options.width) * options.height)},
      {"noise_mean", stats.noise_mean},
      {"noise_p99", stats.noise_p99},
      {"max_pixel",
       [&] {
         double brightest = 0.0;
         for (const glm::vec4& p : rendered.combined.pixels()) brightest = std::max(brightest, grey(p));
         return brightest;
       }()},
      {"max_pixel_off_emitters", brightest_off_emitters(scene, rendered)},
      {"renderer",
       {{"seconds", stats.seconds},
        {"rays",
         {{"primary", stats.primary_rays},
          {"secondary", stats.secondary_rays},
          {"shadow", stats.shadow_rays},
          {"total", stats.total_rays()}}},
        {"rays_per_second_per_core", renderer_per_core},
        {"cpu_seconds", renderer_cpu_seconds},
        {"rays_per_cpu_second", renderer_per_cpu_second}}},
      {"bare_primary",
       {{"seconds", bare.seconds},
        {"rays", bare.rays},
        {"hits", bare.hits},
        {"rays_per_second_per_core", bare_per_core},
        {"cpu_seconds", bare.cpu_seconds},
        {"rays_per_cpu_second", bare_per_cpu_second}}},
      {"ratio", renderer_per_core / bare_per_core},
      {"ratio_cpu_time", renderer_per_cpu_second / bare_per_cpu_second},
      {"noise",
       {{"method",
         "two renders at reduced_spp with other seeds; per-pixel variance (c1-c2)^2/2 scaled by reduced_spp/spp "
         "(an upper bound: Sobol samples converge faster than 1/spp)"},
        {"reduced_spp", noise.reduced_spp},
        {"mean_pixel", noise.mean_pixel},
        {"pixel_rms_standard_error", noise.pixel_rms_standard_error},
        {"mean_pixel_standard_error", noise.mean_pixel_standard_error}}}};
  if (convergence)
    report["convergence"] = {{"reference_spp", convergence->reference_spp},
                             {"reference_seconds", convergence->reference_seconds},
                             {"display_psnr_db", convergence->display_psnr_db},
                             {"max_pixel_over_mean", convergence->max_pixel_over_mean}};
  if (other) {
    const glm::dvec3 ours = frame_mean(rendered.combined), theirs = frame_mean(*other);
    report["compare"] = {{"file", options.compare_exr},
                         {"frame_mean", {ours.x, ours.y, ours.z}},
                         {"other_frame_mean", {theirs.x, theirs.y, theirs.z}},
                         {"display_psnr_db", display_psnr(rendered.combined, *other)}};
  }
  const std::filesystem::path out(options.out);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  write_text_file_atomic(out, report.dump(2) + "\n");

  fmt::print("| trace {}x{}, {} spp, sample {}, {} threads | value |\n| --- | ---: |\n", options.width, options.height,
             spp, options.sample, stats.threads);
  fmt::print("| renderer rays/s/core | {:.3g} |\n", renderer_per_core);
  fmt::print("| bare rtcIntersect1 primary rays/s/core | {:.3g} |\n", bare_per_core);
  fmt::print("| ratio (goal ≥ 0.5) | {:.3f} |\n", renderer_per_core / bare_per_core);
  fmt::print("| rays per CPU second: renderer / bare | {:.3g} / {:.3g} = {:.3f} |\n", renderer_per_cpu_second,
             bare_per_cpu_second, renderer_per_cpu_second / bare_per_cpu_second);
  fmt::print("| seconds per sample | {:.2f} |\n", stats.seconds);
  fmt::print("| rays per camera sample | {:.2f} |\n",
             static_cast<double>(stats.total_rays()) / static_cast<double>(stats.primary_rays));
  fmt::print("| per-pixel standard error (RMS) | {:.4g} |\n", noise.pixel_rms_standard_error);
  fmt::print("| standard error of the mean pixel ({:.4g}) | {:.3g} |\n", noise.mean_pixel,
             noise.mean_pixel_standard_error);
  if (convergence) {
    fmt::print("| display-frame PSNR against {} spp (8-bit, gamma 2.2) | {:.2f} dB |\n", convergence->reference_spp,
               convergence->display_psnr_db);
    fmt::print("| brightest pixel / mean pixel | {:.1f} |\n", convergence->max_pixel_over_mean);
  }
  fmt::print("| brightest pixel off the emitters / mean pixel | {:.1f} |\n",
             report["max_pixel_off_emitters"].get<double>() / std::max(noise.mean_pixel, 1e-30));
  fmt::print("| camera samples per pixel | {:.1f} |\n", report["camera_samples_per_pixel"].get<double>());
  fmt::print("| noise estimate, mean / 99th percentile | {:.4f} / {:.4f} |\n", stats.noise_mean, stats.noise_p99);
  if (other)
    fmt::print("| frame mean (R, G, B), ours / {} | {:.4f} {:.4f} {:.4f} / {:.4f} {:.4f} {:.4f}; PSNR {:.2f} dB |\n",
               options.compare_exr, report["compare"]["frame_mean"][0].get<double>(),
               report["compare"]["frame_mean"][1].get<double>(), report["compare"]["frame_mean"][2].get<double>(),
               report["compare"]["other_frame_mean"][0].get<double>(),
               report["compare"]["other_frame_mean"][1].get<double>(),
               report["compare"]["other_frame_mean"][2].get<double>(),
               report["compare"]["display_psnr_db"].get<double>());
  fmt::print("\nwrote {}\n", out.string());
  return 0;
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-trace", [&] {
    Options options;
    CLI::App app{"Benchmarks the gold renderer against Embree's bare primary-ray loop on one demo sample.",
                 "rayfold-bench-trace"};
    app.add_option("--width", options.width, "image width")->check(CLI::PositiveNumber);
    app.add_option("--height", options.height, "image height")->check(CLI::PositiveNumber);
    app.add_option("--spp", options.spp, "samples per pixel")->check(CLI::PositiveNumber);
    app.add_option("--sample", options.sample, "parameter sample to render");
    app.add_option("--space", options.space, "space.json of the scene");
    app.add_option("--out", options.out, "where to write the JSON results");
    app.add_option("--threads", options.threads, "worker threads (0: all cores)");
    app.add_option("--seed", options.seed, "the render's seed (default: the sample index; the reference's is offset)");
    app.add_option("--reference-spp", options.reference_spp,
                   "also render at this many samples per pixel and report the display-frame PSNR against it")
        ->check(CLI::PositiveNumber);
    app.add_option("--reference-exr", options.reference_exr,
                   "the reference's combined image: read if it exists, else rendered and written there");
    app.add_option("--reference-clamp-indirect", options.reference_clamp_indirect,
                   "the reference's indirect clamp (default 0: unbiased)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--compare", options.compare_exr, "another renderer's frame of the view (linear RGBA EXR)");
    GoldRenderSettings& q = options.quality;
    app.add_option("--clamp-direct", q.clamp_direct, "direct-light clamp (0: off)")->check(CLI::NonNegativeNumber);
    app.add_option("--clamp-indirect", q.clamp_indirect, "indirect-light clamp (0: off)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--noise-threshold", q.noise_threshold, "adaptive sampling's target (0: off)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--min-samples", q.min_samples, "samples before adaptive sampling may stop a pixel")
        ->check(CLI::PositiveNumber);
    bool no_emissive_sampling = false, no_glass_shadows = false;
    app.add_flag("--no-emissive-sampling", no_emissive_sampling, "emissive meshes found by BSDF samples alone");
    app.add_flag("--no-glass-shadows", no_glass_shadows, "glass opaque to shadow rays");
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    q.sample_emissive_meshes = !no_emissive_sampling;
    q.shadows_through_glass = !no_glass_shadows;
    return run(options);
  });
}
