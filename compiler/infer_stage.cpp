// `rayfold-compile infer`: for every object, lighting layer and parameter sample, the texture
// whose rasterized picture matches the gold layer best (docs/design.md, "Charts" to "Least squares"). Per parameter
// block: charts from all its selected samples; then, one diffuse group at a time, the engine's
// TextureInference (engine/infer/texture_inference.h) observes every object at every sample and
// solves. This stage reads the gold layers, traces the ray-traced baseline (trace and infer meet
// here), writes the textures and keeps the statistics: the unit of work that is skipped when up
// to date is that diffuse group, its samples' textures and statistics.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <glm/mat4x4.hpp>
#include <nlohmann/json.hpp>

#include "compiler/report.h"
#include "compiler/stages.h"
#include "compiler/work_dir.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/hash.h"
#include "engine/core/log.h"
#include "engine/core/progress.h"
#include "engine/core/timing.h"
#include "engine/gpu/chart_mip_chain.h"
#include "engine/gpu/object_raster.h"
#include "engine/image/exr_mipmap.h"
#include "engine/image/metrics.h"
#include "engine/infer/chart.h"
#include "engine/infer/texture_inference.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/texture_tracer.h"

namespace rayfold::compiler {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Bumped when inference changes, so earlier results are redone rather than skipped.
constexpr int64_t kInferVersion = 6;
// Largest texture side: a chart's texels with their MIP chain must fit one storage binding.
constexpr uint32_t kMaxTextureSize = 2048;

// Names in files and the report, in InferredLayer and InferenceMethod order.
const char* const kLayers[kInferredLayers] = {"diffuse", "specular"};
const char* const kMethodNames[kInferenceMethods] = {"least_squares", "forward_mapping", "raytraced_texture"};
constexpr size_t kRaytraced = size_t(InferenceMethod::RaytracedTexture);

// A parameter block of one of the staggered block grids.
struct BlockId {
  int stagger = 0;
  size_t index = 0;
};

json fit_json(const LayerFit& s) {
  return {{"squared_error", s.squared_error},     {"values", s.values},
          {"traced_values", s.traced_values},     {"samples", s.samples},
          {"renderings", s.renderings},           {"solves", s.solves},
          {"captured_pixels", s.captured_pixels}, {"wide_pixels", s.wide_pixels},
          {"cg_iterations", s.cg_iterations},     {"texture", {s.texture_width, s.texture_height}}};
}

LayerFit fit_from_json(const json& j) {
  LayerFit s;
  for (size_t m = 0; m < kInferenceMethods; ++m) s.squared_error[m] = j.at("squared_error").at(m).get<double>();
  s.values = j.at("values").get<double>();
  s.traced_values = j.at("traced_values").get<double>();
  s.samples = j.at("samples").get<int64_t>();
  s.renderings = j.at("renderings").get<int64_t>();
  // Absent from groups inferred before the capture counted them.
  s.captured_pixels = j.value("captured_pixels", int64_t{0});
  s.wide_pixels = j.value("wide_pixels", int64_t{0});
  s.solves = j.at("solves").get<int64_t>();
  s.cg_iterations = j.at("cg_iterations").get<int64_t>();
  s.texture_width = j.at("texture").at(0).get<uint32_t>();
  s.texture_height = j.at("texture").at(1).get<uint32_t>();
  return s;
}

// What one diffuse group (or a whole run) measured.
struct GroupStats {
  std::map<std::string, std::map<std::string, LayerFit>> objects;  // object → layer → sums
  int64_t samples = 0;
  double capture_seconds = 0, solve_seconds = 0, baseline_seconds = 0;
  int64_t imported_samples = 0;  // gold layers imported from another renderer
  // Per object, the samples at which it covers no pixel enough to be inferred (no texture).
  std::map<std::string, std::set<size_t>> unseen;

  void merge(const GroupStats& o) {
    for (const auto& [object, layers] : o.objects)
      for (const auto& [layer, stats] : layers) objects[object][layer].merge(stats);
    for (const auto& [object, samples] : o.unseen) unseen[object].insert(samples.begin(), samples.end());
    samples += o.samples;
    imported_samples += o.imported_samples;
    capture_seconds += o.capture_seconds;
    solve_seconds += o.solve_seconds;
    baseline_seconds += o.baseline_seconds;
  }
  json to_json() const {
    json j = {{"samples", samples},
              {"imported_samples", imported_samples},
              {"capture_seconds", capture_seconds},
              {"solve_seconds", solve_seconds},
              {"baseline_seconds", baseline_seconds},
              {"unseen", unseen},
              {"objects", json::object()}};
    for (const auto& [object, layers] : objects)
      for (const auto& [layer, stats] : layers) j["objects"][object][layer] = fit_json(stats);
    return j;
  }
  static GroupStats from_json(const json& j) {
    GroupStats g;
    g.samples = j.at("samples").get<int64_t>();
    g.imported_samples = j.at("imported_samples").get<int64_t>();
    g.capture_seconds = j.at("capture_seconds").get<double>();
    g.solve_seconds = j.at("solve_seconds").get<double>();
    g.baseline_seconds = j.at("baseline_seconds").get<double>();
    g.unseen = j.at("unseen").get<std::map<std::string, std::set<size_t>>>();
    for (const auto& [object, layers] : j.at("objects").items())
      for (const auto& [layer, stats] : layers.items()) g.objects[object][layer] = fit_from_json(stats);
    return g;
  }
};

json chart_json(const std::string& name, const Chart& c) {
  const glm::mat3x2& m = c.mapping.uv_to_texture;
  return {{"object", name},
          {"visible_triangles", c.visible_triangles},
          {"covered_pixels", c.covered_pixels},
          {"width", c.width},
          {"height", c.height},
          {"used_width", c.used_width},
          {"used_height", c.used_height},
          // Row-major 2×3: (s, t) = M·(u, v, 1) after the branch cut.
          {"uv_to_texture", {m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1]}},
          {"cut_u", c.mapping.cut_u},
          {"cut_v", c.mapping.cut_v},
          {"cut", {c.mapping.cut.x, c.mapping.cut.y}},
          {"wraps_u", c.mapping.wraps_u},
          {"wraps_v", c.mapping.wraps_v},
          {"max_singular_value", c.max_singular_value}};
}

// A solved or baseline texture as the MIP images of its layout.
// A texture's MIP chain as the EXR stores it: the layout's levels, and below them (bilinear
// filtering solves level 0 alone) the chain rebuilt from level 0 as encode and the player rebuild it.
std::vector<Image> texture_levels(const TexelLayout& layout, std::span<const glm::vec3> texels, const Chart& chart) {
  std::vector<Image> levels;
  for (uint32_t l = 0; l < layout.levels; ++l) {
    Image level(static_cast<int>(layout.level_width(l)), static_cast<int>(layout.level_height(l)));
    for (uint32_t y = 0; y < layout.level_height(l); ++y)
      for (uint32_t x = 0; x < layout.level_width(l); ++x)
        level.at(int(x), int(y)) = glm::vec4(texels[layout.column(l, x, y)], 1.0f);
    levels.push_back(std::move(level));
  }
  if (layout.levels == 1) return gpu::build_used_region_mips(levels[0], chart.used_width, chart.used_height);
  return levels;
}

class InferStage {
 public:
  InferStage(const GlobalOptions& global, const InferOptions& options)
      : options_(options),
        space_(ParameterSpace::load(options.space_file)),
        scene_(space_.load_scene()),
        context_(global.device) {
    const ImageSettings& image = space_.image();
    width_ = static_cast<uint32_t>(image.width);
    height_ = static_cast<uint32_t>(image.height);
    supersampling_ = std::max(1, image.supersampling);
    camera_ = static_cast<size_t>(space_.camera_index());
    samples_ = samples_with_gold(space_, options.samples, options.work_dir);
    for (size_t s : samples_) gold_keys_[s] = read_key_file(sample_paths(options.work_dir, s).gold_key);
    scene_hash_ = hash_bytes(read_file(space_.scene_path())).hex();
  }

  int run() {
    // Each object belongs to one of the staggered block grids; a sample is visited once per grid,
    // for the objects of that grid.
    const size_t grids = grid_count();
    // With staggered grids each sample is visited once per grid: counting those as "samples"
    // made a 256-sample space read "69/512 samples".
    progress_.emplace("infer", samples_.size() * grids, grids > 1 ? "sample visits" : "samples");
    GroupStats total;
    size_t skipped = 0;
    for (int stagger = 0; stagger < int(grids); ++stagger) {
      std::map<size_t, std::vector<size_t>> blocks;
      for (size_t s : samples_) blocks[space_.block_of(s, stagger)].push_back(s);
      for (const auto& [block, samples] : blocks) {
        const auto [stats, skipped_samples] = run_block(BlockId{stagger, block}, samples);
        total.merge(stats);
        skipped += skipped_samples;
      }
    }
    progress_->finish();
    skipped /= grids;
    if (skipped) log::info("infer: {} sample{} already up to date, skipped", skipped, skipped == 1 ? "" : "s");
    for (const std::string& note : unseen_notes(total)) log::warn("infer: {}", note);
    update_report(options_.work_dir, "infer", report_section(total, skipped));
    return 0;
  }

 private:
  // The staggered block grids that hold objects: how many times each sample is visited.
  size_t grid_count() const { return std::min<size_t>(size_t(space_.block_grids()), scene_.objects.size()); }

  // A diffuse group: the samples of a block that differ only along viewpoint dimensions.
  std::map<std::vector<int>, std::vector<size_t>> diffuse_groups(const std::vector<size_t>& samples) const {
    std::map<std::vector<int>, std::vector<size_t>> groups;
    for (size_t s : samples) {
      std::vector<int> key = space_.multi_index(s);
      for (size_t d = 0; d < key.size(); ++d)
        if (space_.dimensions()[d].viewpoint) key[d] = -1;
      groups[key].push_back(s);
    }
    return groups;
  }

  void add_settings(Hasher& h) const {
    h.add("rayfold-infer").add(kInferVersion).add(scene_hash_).add(static_cast<int64_t>(camera_));
    h.add(gpu::to_string(options_.filter)).add(double{options_.coverage_threshold}).add(int64_t{supersampling_});
    h.add(int64_t{options_.baselines}).add(int64_t{options_.baseline_spp});
    h.add(double{options_.max_texels_per_pixel}).add(double{options_.tolerance});
  }

  std::pair<GroupStats, size_t> run_block(BlockId block, const std::vector<size_t>& samples) {
    const fs::path dir = block_dir(options_.work_dir, block.stagger, block.index);
    // Charts depend on every selected sample of the block, so each group's key includes them.
    Hasher block_hasher;
    add_settings(block_hasher);
    block_hasher.add(int64_t{block.stagger});
    for (size_t s : samples) block_hasher.add(static_cast<int64_t>(s)).add(gold_keys_.at(s));
    const std::string block_key = block_hasher.finish().hex();

    struct Group {
      size_t index;
      std::vector<size_t> samples;
      Hash128 key;
      fs::path stats_file, key_file;
    };
    std::vector<Group> groups;
    for (const auto& [id, members] : diffuse_groups(samples)) {
      Hasher h;
      h.add(block_key);
      for (size_t s : members) h.add(static_cast<int64_t>(s));
      const size_t g = groups.size();
      groups.push_back(
          {g, members, h.finish(), dir / fmt::format("group-{}.json", g), dir / fmt::format("group-{}.key", g)});
    }

    GroupStats stats;
    size_t skipped = 0;
    std::vector<const Group*> todo;
    for (const Group& g : groups) {
      if (is_up_to_date(g.stats_file, g.key_file, g.key)) {
        stats.merge(GroupStats::from_json(json::parse(read_text_file(g.stats_file))));
        skipped += g.samples.size();
        progress_->advance(g.samples.size());
      } else {
        todo.push_back(&g);
      }
    }
    if (todo.empty()) return {stats, skipped};

    BlockWork work = prepare_block(block, samples, dir);
    for (const Group* g : todo) {
      GroupStats group = run_group(work, g->samples);
      write_text_file_atomic(g->stats_file, group.to_json().dump(1) + "\n");
      // The key goes last: a run killed before it redoes this group.
      write_text_file_atomic(g->key_file, g->key.hex() + "\n");
      stats.merge(group);
    }
    return {stats, skipped};
  }

  // What all groups of a block share: its charts, the scene with their branch cuts, and the
  // inference on it (which carries warm starts from one group's solves to the next).
  struct BlockWork {
    BlockId block;
    std::vector<std::optional<Chart>> charts;  // none: no selected sample of the block sees it
    Scene cut_scene;
    std::unique_ptr<TextureInference> inference;
  };

  BlockWork prepare_block(BlockId block, const std::vector<size_t>& samples, const fs::path& dir) {
    BlockWork work;
    work.block = block;
    ChartBuilder builder(context_, scene_, width_, height_);
    for (size_t s : samples) {
      Scene posed = scene_;
      space_.apply(posed, s);
      builder.add_sample(posed, posed.cameras[camera_]);
    }
    ChartSettings settings;
    settings.max_texture_size = kMaxTextureSize;
    settings.max_texels_per_pixel = options_.max_texels_per_pixel;
    work.cut_scene = scene_;
    json charts = json::array();
    for (size_t o = 0; o < scene_.objects.size(); ++o) {
      if (space_.stagger_of_object(o) != block.stagger) {  // another grid's object
        work.charts.emplace_back();
        continue;
      }
      const Chart chart = builder.chart(o, settings);
      const std::string& name = scene_.objects[o].name;
      if (chart.visible_triangles == 0) {  // unseen at every sample of the block (run_group says so)
        work.charts.emplace_back();
        continue;
      }
      charts.push_back(chart_json(name, chart));
      work.cut_scene.objects[o].mesh = gpu::with_branch_cut(scene_.objects[o].mesh, chart.mapping);
      work.charts.emplace_back(chart);
    }
    const ParameterSpace::BlockRange range = space_.block_range(block.index, block.stagger);
    write_text_file_atomic(dir / "charts.json", json{{"version", 2},
                                                     {"stagger", block.stagger},
                                                     {"block", block.index},
                                                     {"first", range.first},
                                                     {"count", range.count},
                                                     {"charts", charts}}
                                                        .dump(1) +
                                                    "\n");
    const InferenceSettings inference{.filter = options_.filter,
                                      .supersampling = supersampling_,
                                      .coverage_threshold = options_.coverage_threshold,
                                      .tolerance = options_.tolerance,
                                      .forward_mapping = options_.baselines};
    work.inference =
        std::make_unique<TextureInference>(context_, work.cut_scene, work.charts, width_, height_, inference);
    return work;
  }

  // An object seen by a block but covering no pixel enough at one of its samples gets a marker
  // instead of textures there, so encode can tell "unseen" from "not inferred yet".
  void mark_unseen(size_t sample, const std::string& object) {
    const fs::path dir = sample_paths(options_.work_dir, sample).dir / "textures";
    for (const char* layer : kLayers) fs::remove(dir / fmt::format("{}.{}.exr", object, layer));
    write_text_file_atomic(dir / fmt::format("{}.unseen", object), "covers no pixel enough to be inferred\n");
  }

  void write_texture(size_t sample, const std::string& object, const char* layer, const TexelLayout& layout,
                     const Chart& chart, std::span<const glm::vec3> texels, BlockId block) {
    fs::remove(sample_paths(options_.work_dir, sample).dir / "textures" / fmt::format("{}.unseen", object));
    MipmapExr file;
    file.levels = texture_levels(layout, texels, chart);
    file.attributes = {{"object", object},
                       {"layer", layer},
                       {"sample", std::to_string(sample)},
                       {"stagger", std::to_string(block.stagger)},
                       {"block", std::to_string(block.index)},
                       {"filter", gpu::to_string(options_.filter)}};
    write_mipmap_exr(sample_paths(options_.work_dir, sample).dir / "textures" / fmt::format("{}.{}.exr", object, layer),
                     file);
  }

  GroupStats run_group(BlockWork& work, const std::vector<size_t>& samples) {
    GroupStats stats;
    double traced_seconds = 0;
    for (size_t s : samples) {
      const SamplePaths paths = sample_paths(options_.work_dir, s);
      Scene posed = work.cut_scene;
      space_.apply(posed, s);
      const Camera& camera = posed.cameras[camera_];
      const GoldLayers gold = read_gold_layers(paths.gold);
      // Tracing our renderer into the texture is a baseline for our own gold frames only: set
      // against another renderer's frames it measures the renderers' difference, not inference.
      const auto renderer = gold.attributes.find("renderer");
      const bool imported = renderer != gold.attributes.end() && renderer->second == "import";
      if (imported) stats.imported_samples += 1;
      if (gold.width != int(width_) || gold.height != int(height_))
        throw bad_input("gold layers are {}x{}, the space asks for {}x{}", gold.width, gold.height, width_, height_)
            .in_file(paths.gold.string());

      std::optional<TextureTracer> tracer;  // the ray-traced baseline's, built once per sample
      for (size_t o = 0; o < scene_.objects.size(); ++o) {
        if (!work.charts[o]) continue;
        const std::string& name = scene_.objects[o].name;
        const ObjectLayers* layers = gold.find(name);
        if (!layers) throw bad_input("gold layers have no object '{}'", name).in_file(paths.gold.string());
        if (!work.inference->observe(o, posed, camera, {layers->coverage, layers->diffuse, layers->specular}, s)) {
          stats.unseen[name].insert(s);  // seen by the block, but too little of any pixel at this sample
          mark_unseen(s, name);
          continue;
        }
        if (options_.baselines && !imported) {
          const auto start = Clock::now();
          if (!tracer) tracer.emplace(posed, GoldRenderSettings(), options_.threads);
          const TracedTexture traced =
              trace_texture(*tracer, posed, camera, o, *work.charts[o], s, work.inference->texel_levels_to_trace(o));
          work.inference->measure_traced(o, traced.diffuse, traced.specular);
          traced_seconds += seconds_since(start);
        }
      }
      ++stats.samples;
      progress_->advance();
    }

    const GroupTextures group = work.inference->solve_group();
    stats.capture_seconds = group.seconds.capture;
    stats.solve_seconds = group.seconds.solve;
    stats.baseline_seconds = group.seconds.baselines + traced_seconds;
    for (const ObjectTextures& textures : group.objects) {
      const std::string& name = scene_.objects[textures.object].name;
      const Chart& chart = *work.charts[textures.object];
      for (size_t i = 0; i < textures.samples.size(); ++i) {
        write_texture(textures.samples[i], name, "specular", textures.layout, chart, textures.specular[i], work.block);
        write_texture(textures.samples[i], name, "diffuse", textures.layout, chart, textures.diffuse, work.block);
      }
      for (size_t l = 0; l < kInferredLayers; ++l) stats.objects[name][kLayers[l]] = textures.fit[l];
    }
    // Objects of this grid that no sample of the block sees have no chart and no texture.
    for (size_t o = 0; o < scene_.objects.size(); ++o)
      if (!work.charts[o] && space_.stagger_of_object(o) == work.block.stagger)
        stats.unseen[scene_.objects[o].name].insert(samples.begin(), samples.end());
    return stats;
  }

  // The ray-traced baseline (docs/design.md, "Baselines"): our renderer's transport traced
  // straight into the object's chart texture at this sample, at the texels its rows see and as finely as they see them.
  TracedTexture trace_texture(const TextureTracer& tracer, const Scene& posed, const Camera& camera, size_t o,
                              const Chart& chart, size_t sample, std::vector<uint8_t> texel_levels) const {
    TextureTraceRequest trace;
    trace.object = o;
    trace.width = chart.width;
    trace.height = chart.height;
    for (const glm::vec2& uv : posed.objects[o].mesh.uvs)
      trace.texture_coordinates.push_back(chart.mapping.uv_to_texture * glm::vec3(uv, 1.0f));
    trace.eye = glm::vec3(glm::inverse(posed.view_matrix(camera))[3]);
    trace.samples_per_texel = options_.baseline_spp;
    trace.seed = sample;
    trace.texel_levels = std::move(texel_levels);
    return tracer.trace(trace);
  }

  // One line per object however many samples: a camera path through a room leaves walls out
  // of view at many of them.
  std::vector<std::string> unseen_notes(const GroupStats& total) const {
    std::vector<std::string> notes;
    for (const auto& [object, unseen] : total.unseen) {
      const std::vector<size_t> list(unseen.begin(), unseen.end());
      if (list.size() == samples_.size())
        notes.push_back(fmt::format("object '{}' is seen by no sample: it has no texture", object));
      else
        notes.push_back(
            fmt::format("object '{}' covers no pixel enough at {} of {} samples ({}): it has no texture there", object,
                        list.size(), samples_.size(), format_sample_list(list)));
    }
    return notes;
  }

  static json unseen_lists(const GroupStats& total) {
    json out = json::object();
    for (const auto& [object, unseen] : total.unseen)
      out[object] = format_sample_list(std::vector<size_t>(unseen.begin(), unseen.end()));
    return out;
  }

  // PSNR per method over what it was evaluated on; no error at all (a black layer inferred
  // black) has no finite PSNR: null. The ray-traced baseline is left out where it was not
  // evaluated (imported gold frames).
  json method_psnrs(const LayerFit& s) const {
    json psnr = json::object();
    for (size_t m = 0; m < kInferenceMethods; ++m) {
      if (m != size_t(InferenceMethod::LeastSquares) && !options_.baselines) continue;
      const double values = m == kRaytraced ? s.traced_values : s.values;
      if (m == kRaytraced && values == 0 && s.values > 0) continue;
      const double db = values > 0 ? psnr_db(s.squared_error[m] / values) : 0.0;
      psnr[kMethodNames[m]] = std::isfinite(db) ? json(db) : json(nullptr);
    }
    return psnr;
  }

  json report_section(const GroupStats& total, size_t skipped) const {
    // Per sample, not per visit: with staggered grids each sample is visited once per grid, and
    // a sample's cost is what all its visits took.
    const double n = std::max<double>(double(total.samples) / double(std::max<size_t>(grid_count(), 1)), 1.0);
    json objects = json::object();
    for (const auto& [object, layers] : total.objects)
      for (const auto& [layer, s] : layers) {
        objects[object][layer] = {{"psnr_db", method_psnrs(s)},
                                  {"renderings_per_sample", s.samples ? double(s.renderings) / double(s.samples) : 0.0},
                                  {"wide_pixel_share",
                                   s.captured_pixels ? double(s.wide_pixels) / double(s.captured_pixels) : 0.0},
                                  {"cg_iterations", s.solves ? double(s.cg_iterations) / double(s.solves) : 0.0},
                                  {"solves", s.solves},
                                  {"samples", s.samples},
                                  {"texture", {s.texture_width, s.texture_height}}};
      }
    // Pooled over every object and layer: the error of the whole inferred picture.
    LayerFit pooled;
    for (const auto& [object, layers] : total.objects)
      for (const auto& [layer, s] : layers) pooled.merge(s);
    // Capture counts once per object (its layers share one capture), per sample that saw it.
    double passes = 0;
    int64_t captured = 0, wide = 0;
    for (const auto& [object, layers] : total.objects)
      if (!layers.empty()) {
        const LayerFit& s = layers.begin()->second;
        if (s.samples) passes += double(s.renderings) / double(s.samples);
        captured += s.captured_pixels, wide += s.wide_pixels;
      }
    json section = {{"samples", samples_.size()},
                    {"psnr_db", method_psnrs(pooled)},
                    {"inferred", samples_.size() - skipped},
                    {"skipped", skipped},
                    {"filter", gpu::to_string(options_.filter)},
                    {"coverage_threshold", options_.coverage_threshold},
                    {"max_texels_per_pixel", options_.max_texels_per_pixel},
                    {"tolerance", options_.tolerance},
                    {"baseline_samples_per_texel", options_.baselines ? options_.baseline_spp : 0},
                    {"renderings_per_sample", passes},
                    {"wide_pixel_share", captured ? double(wide) / double(captured) : 0.0},
                    {"seconds_per_sample",
                     {{"capture", total.capture_seconds / n},
                      {"solve", total.solve_seconds / n},
                      {"baselines", total.baseline_seconds / n}}},
                    {"objects", objects},
                    {"unseen", unseen_lists(total)},
                    {"notes", unseen_notes(total)}};
    if (options_.baselines && total.imported_samples > 0)
      section["not_applicable"] = {
          {"raytraced_texture",
           fmt::format(
               "{} of {} samples have gold frames imported from another renderer: tracing ours into the texture "
               "would measure the two renderers' difference, not inference{}",
               total.imported_samples, total.samples,
               total.imported_samples < total.samples ? " (its PSNR covers the other samples only)" : "")}};
    // Against the gold render's cost per sample, when this work directory rendered it.
    const json report = read_report(options_.work_dir);
    if (report.contains("render") && report["render"].value("seconds_per_sample", 0.0) > 0) {
      const double gold = report["render"]["seconds_per_sample"].get<double>();
      section["fraction_of_gold_render"] = (total.capture_seconds + total.solve_seconds) / n / gold;
    }
    return section;
  }

  const InferOptions& options_;
  ParameterSpace space_;
  Scene scene_;
  gpu::Context context_;
  uint32_t width_ = 0, height_ = 0;
  int supersampling_ = 1;
  size_t camera_ = 0;
  std::vector<size_t> samples_;
  std::map<size_t, std::string> gold_keys_;
  std::string scene_hash_;
  std::optional<ProgressBar> progress_;
};

}  // namespace

int run_infer(const GlobalOptions& global, const InferOptions& options) { return InferStage(global, options).run(); }

}  // namespace rayfold::compiler
