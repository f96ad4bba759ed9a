// `rayfold-compile infer`: for every object, lighting layer and parameter sample, the texture
// whose rasterized picture matches the gold layer best (docs/design.md, "Charts" to "Least squares"). Per parameter
// block: charts from all its selected samples; per sample and object: the rendering matrix by
// texel identifiers at the supersampled resolution, filtered to display pixels; then the solves.
// The specular layer is solved per sample, the diffuse layer once per value of the non-view
// parameters from every viewpoint of the block stacked (eq. 3.7). The unit of work that is
// skipped when up to date is that diffuse group: its samples' textures and statistics.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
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
#include "engine/gpu/object_raster.h"
#include "engine/image/exr_mipmap.h"
#include "engine/image/metrics.h"
#include "engine/infer/chart.h"
#include "engine/infer/display_filter.h"
#include "engine/infer/forward_mapping.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/texel_id_capture.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/texture_tracer.h"

namespace rayfold::compiler {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// Bumped when inference changes, so earlier results are redone rather than skipped.
constexpr int64_t kInferVersion = 4;
// Largest texture side: a chart's texels with their MIP chain must fit one storage binding.
constexpr uint32_t kMaxTextureSize = 2048;

const char* const kLayers[] = {"diffuse", "specular"};
enum Method { LeastSquares, ForwardMapping, RaytracedTexture, kMethods };
const char* const kMethodNames[] = {"least_squares", "forward_mapping", "raytraced_texture"};

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// A parameter block of one of the staggered block grids.
struct BlockId {
  int stagger = 0;
  size_t index = 0;
};

// Sums over samples of one object's layer; groups add up into the report.
struct LayerStats {
  double squared_error[kMethods] = {};  // over every row and colour channel
  double values = 0;                    // rows × 3
  double traced_values = 0;             // rows × 3 the ray-traced baseline was evaluated over
  int64_t samples = 0;                  // samples that gave rows
  int64_t renderings = 0;               // capture passes over those samples
  int64_t solves = 0;
  int64_t cg_iterations = 0;
  uint32_t texture_width = 0, texture_height = 0;

  void add_errors(const RenderingMatrix& a, std::span<const glm::vec3> b, Method method, std::span<const glm::vec3> x) {
    const std::vector<glm::vec3> ax = a.multiply(x);
    double sum = 0;
    for (size_t r = 0; r < ax.size(); ++r) {
      const glm::dvec3 d = glm::dvec3(ax[r]) - glm::dvec3(b[r]);
      sum += glm::dot(d, d);
    }
    squared_error[method] += sum;
    if (method == LeastSquares) values += 3.0 * double(ax.size());
    if (method == RaytracedTexture) traced_values += 3.0 * double(ax.size());
  }
  void merge(const LayerStats& o) {
    for (int m = 0; m < kMethods; ++m) squared_error[m] += o.squared_error[m];
    values += o.values;
    traced_values += o.traced_values;
    samples += o.samples;
    renderings += o.renderings;
    solves += o.solves;
    cg_iterations += o.cg_iterations;
    texture_width = std::max(texture_width, o.texture_width);
    texture_height = std::max(texture_height, o.texture_height);
  }
  json to_json() const {
    return {{"squared_error", squared_error}, {"values", values},   {"traced_values", traced_values}, {"samples", samples},
            {"renderings", renderings},       {"solves", solves},   {"cg_iterations", cg_iterations},
            {"texture", {texture_width, texture_height}}};
  }
  static LayerStats from_json(const json& j) {
    LayerStats s;
    for (int m = 0; m < kMethods; ++m) s.squared_error[m] = j.at("squared_error").at(m).get<double>();
    s.values = j.at("values").get<double>();
    s.traced_values = j.at("traced_values").get<double>();
    s.samples = j.at("samples").get<int64_t>();
    s.renderings = j.at("renderings").get<int64_t>();
    s.solves = j.at("solves").get<int64_t>();
    s.cg_iterations = j.at("cg_iterations").get<int64_t>();
    s.texture_width = j.at("texture").at(0).get<uint32_t>();
    s.texture_height = j.at("texture").at(1).get<uint32_t>();
    return s;
  }
};

// What one diffuse group (or a whole run) measured.
struct GroupStats {
  std::map<std::string, std::map<std::string, LayerStats>> objects;  // object → layer → stats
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
      for (const auto& [layer, stats] : layers) j["objects"][object][layer] = stats.to_json();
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
      for (const auto& [layer, stats] : layers.items()) g.objects[object][layer] = LayerStats::from_json(stats);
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
std::vector<Image> texture_levels(const TexelLayout& layout, std::span<const glm::vec3> texels) {
  std::vector<Image> levels;
  for (uint32_t l = 0; l < layout.levels; ++l) {
    Image level(static_cast<int>(layout.level_width(l)), static_cast<int>(layout.level_height(l)));
    for (uint32_t y = 0; y < layout.level_height(l); ++y)
      for (uint32_t x = 0; x < layout.level_width(l); ++x)
        level.at(int(x), int(y)) = glm::vec4(texels[layout.column(l, x, y)], 1.0f);
    levels.push_back(std::move(level));
  }
  return levels;
}

std::vector<glm::vec3> rgb(std::span<const glm::vec4> texels) {
  std::vector<glm::vec3> out(texels.size());
  for (size_t i = 0; i < texels.size(); ++i) out[i] = glm::vec3(texels[i]);
  return out;
}

// Level 0 of a traced texture (alpha: the fraction of the texel on the surface), every other
// level and every texel off the surface filled as for forward mapping.
std::vector<glm::vec3> traced_texels(const Image& traced, const TexelLayout& layout) {
  std::vector<glm::vec4> texels(layout.texel_count(), glm::vec4(0.0f));
  for (uint32_t y = 0; y < layout.height; ++y)
    for (uint32_t x = 0; x < layout.width; ++x) texels[layout.column(0, x, y)] = traced.at(int(x), int(y));
  fill_and_build_mips(texels, layout);
  return rgb(texels);
}

// Layers are linear radiance, not LDR: the range penalty's top is the largest value the gold
// layer holds in the rows being fit (at least 1), so it stops overshoot without clipping.
SolveSettings with_range_of(SolveSettings settings, std::span<const std::span<const glm::vec3>> targets) {
  float top = 1.0f;
  for (const auto& rows : targets)
    for (const glm::vec3& b : rows) top = std::max({top, b.x, b.y, b.z});
  settings.range_max = top;
  return settings;
}

// One object's view of one sample: its display-resolution matrix over the pixels the gold
// coverage lets constrain it, and the segmented layers at those rows.
struct ObjectView {
  RenderingMatrix matrix;
  RenderingMatrix bilinear;  // level 0 at display resolution, for the forward-mapping baseline
  std::vector<glm::vec3> target[2];  // diffuse, specular
  Image segmented[2];
  size_t sample = 0;
  int renderings = 0;
};

class InferStage {
 public:
  InferStage(const GlobalOptions& global, const InferOptions& options)
      : options_(options), space_(ParameterSpace::load(options.space_file)), scene_(space_.load_scene()),
        context_(global.device) {
    const ImageSettings& image = space_.image();
    width_ = static_cast<uint32_t>(image.width);
    height_ = static_cast<uint32_t>(image.height);
    supersampling_ = std::max(1, image.supersampling);
    camera_ = static_cast<size_t>(space_.camera_index());
    // Checked before anything is written, so a bad list or a missing gold image leaves the
    // work directory untouched.
    samples_ = options.samples.empty()
                   ? parse_sample_list(fmt::format("0-{}", space_.sample_count() - 1), space_.sample_count())
                   : parse_sample_list(options.samples, space_.sample_count());
    for (size_t s : samples_) {
      const SamplePaths paths = sample_paths(options.work_dir, s);
      if (!fs::exists(paths.gold) || !fs::exists(paths.gold_key))
        throw bad_input("sample {} has no gold layers in {}: run `rayfold-compile render` or `import` first", s,
                        paths.dir.string());
      gold_keys_[s] = read_key_file(paths.gold_key);
    }
    scene_hash_ = hash_bytes(read_file(space_.scene_path())).hex();
  }

  int run() {
    // Each object belongs to one of the staggered block grids; a sample is visited once per grid,
    // for the objects of that grid.
    const size_t grids = std::min<size_t>(size_t(space_.block_grids()), scene_.objects.size());
    progress_.emplace("infer", samples_.size() * grids, "samples");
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
      groups.push_back({g, members, h.finish(), dir / fmt::format("group-{}.json", g), dir / fmt::format("group-{}.key", g)});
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

  // What all groups of a block share: its charts, the scene with their branch cuts, the capture
  // built on it, and the warm starts carried from one solve to the next.
  struct BlockWork {
    BlockId block;
    std::vector<std::optional<Chart>> charts;  // none: no selected sample of the block sees it
    Scene cut_scene;
    std::unique_ptr<TexelIdCapture> capture;
    std::vector<std::vector<glm::vec3>> warm[2];  // per layer and object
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
    work.cut_scene = scene_;
    json charts = json::array();
    for (size_t o = 0; o < scene_.objects.size(); ++o) {
      if (space_.stagger_of_object(o) != block.stagger) {  // another grid's object
        work.charts.emplace_back();
        continue;
      }
      Chart chart = builder.chart(o, settings);
      const std::string& name = scene_.objects[o].name;
      // The stretch bound sets the resolution by the nearest part of the object, so a floor
      // seen at grazing angles gets far more texels than pixels, unknowns only the pyramidal
      // term decides. Halve the resolution until the used texels are at most
      // max_texels_per_pixel times the pixels a sample covers.
      const double pixels = double(chart.covered_pixels) / double(samples.size());
      ChartSettings reduced = settings;
      while (chart.visible_triangles > 0 && pixels > 0 &&
             double(chart.used_width) * chart.used_height > options_.max_texels_per_pixel * pixels && chart.width > 1 &&
             chart.height > 1 && reduced.reduction_exponent < 16) {
        ++reduced.reduction_exponent;
        chart = builder.chart(o, reduced);
      }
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
                                                     {"charts", charts}}.dump(1) + "\n");
    work.capture = std::make_unique<TexelIdCapture>(context_, work.cut_scene);
    for (auto& w : work.warm) w.resize(scene_.objects.size());
    return work;
  }

  CaptureRequest request_for(size_t object, const Chart& chart, gpu::FilterMode filter, uint32_t w, uint32_t h) const {
    CaptureRequest r;
    r.object = object;
    r.texture_width = chart.width;
    r.texture_height = chart.height;
    r.filter = filter;
    r.image_width = w;
    r.image_height = h;
    r.uv_transform = chart.mapping.uv_to_texture;
    r.address_u = chart.mapping.wraps_u ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp;
    r.address_v = chart.mapping.wraps_v ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp;
    return r;
  }

  // An object seen by a block but covering no pixel enough at one of its samples gets a marker
  // instead of textures there, so encode can tell "unseen" from "not inferred yet".
  void mark_unseen(size_t sample, const std::string& object) {
    const fs::path dir = sample_paths(options_.work_dir, sample).dir / "textures";
    for (const char* layer : kLayers) fs::remove(dir / fmt::format("{}.{}.exr", object, layer));
    write_text_file_atomic(dir / fmt::format("{}.unseen", object), "covers no pixel enough to be inferred\n");
  }

  void write_texture(size_t sample, const std::string& object, const char* layer, const TexelLayout& layout,
                     std::span<const glm::vec3> texels, BlockId block) {
    fs::remove(sample_paths(options_.work_dir, sample).dir / "textures" / fmt::format("{}.unseen", object));
    MipmapExr file;
    file.levels = texture_levels(layout, texels);
    file.attributes = {{"object", object}, {"layer", layer}, {"sample", std::to_string(sample)},
                       {"stagger", std::to_string(block.stagger)}, {"block", std::to_string(block.index)}, {"filter", gpu::to_string(options_.filter)}};
    write_mipmap_exr(sample_paths(options_.work_dir, sample).dir / "textures" / fmt::format("{}.{}.exr", object, layer), file);
  }

  GroupStats run_group(BlockWork& work, const std::vector<size_t>& samples) {
    GroupStats stats;
    const size_t objects = scene_.objects.size();
    std::vector<std::vector<ObjectView>> views(objects);  // per object, the group's viewpoints
    const PixelFilter pixel_filter;
    const DisplayFilterSettings display{.supersampling = supersampling_, .coverage_threshold = options_.coverage_threshold};
    SolveSettings solve;
    solve.tolerance = options_.tolerance;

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

      for (size_t o = 0; o < objects; ++o) {
        if (!work.charts[o]) continue;
        const Chart& chart = *work.charts[o];
        const std::string& name = scene_.objects[o].name;
        const ObjectLayers* layers = gold.find(name);
        if (!layers) throw bad_input("gold layers have no object '{}'", name).in_file(paths.gold.string());

        auto start = Clock::now();
        CaptureStats capture_stats;
        const RenderingMatrix supersampled = work.capture->capture(
            posed, camera, request_for(o, chart, options_.filter, width_ * supersampling_, height_ * supersampling_),
            &capture_stats);
        std::vector<bool> constrains(size_t{width_} * height_, false);
        for (size_t p = 0; p < constrains.size(); ++p) constrains[p] = layers->coverage.pixels()[p].x >= options_.coverage_threshold;
        ObjectView view;
        view.matrix = keep_rows(filter_to_display(supersampled, pixel_filter, display), constrains);
        view.sample = s;
        view.renderings = int(capture_stats.renderings);
        stats.capture_seconds += seconds_since(start);
        if (view.matrix.rows() == 0) {  // seen by the block, but too little of any pixel at this sample
          stats.unseen[name].insert(s);
          mark_unseen(s, name);
          continue;
        }
        const Image* layer_images[2] = {&layers->diffuse, &layers->specular};
        for (int l = 0; l < 2; ++l) {
          view.segmented[l] = segment_layer(*layer_images[l], layers->coverage, options_.coverage_threshold);
          view.target[l] = row_values(view.matrix, view.segmented[l]);
        }
        const TexelLayout& layout = view.matrix.texels;
        for (int l = 0; l < 2; ++l) {
          LayerStats& ls = stats.objects[name][kLayers[l]];
          ls.samples += 1;
          ls.renderings += view.renderings;
          ls.texture_width = layout.width;
          ls.texture_height = layout.height;
        }

        // The specular layer depends on the viewpoint: one solve per sample.
        start = Clock::now();
        const SolveResult specular =
            solve_textures(context_, view.matrix, view.target[1], with_range_of(solve, std::vector<std::span<const glm::vec3>>{view.target[1]}), work.warm[1][o]);
        stats.solve_seconds += seconds_since(start);
        work.warm[1][o] = specular.texels;
        LayerStats& ls = stats.objects[name]["specular"];
        ls.solves += 1;
        ls.cg_iterations += specular.iterations;
        ls.add_errors(view.matrix, view.target[1], LeastSquares, specular.texels);
        write_texture(s, name, "specular", layout, specular.texels, work.block);

        if (options_.baselines) {
          start = Clock::now();
          add_baselines(*work.capture, posed, camera, o, chart, view, !imported, stats.objects[name]);
          stats.baseline_seconds += seconds_since(start);
        }
        views[o].push_back(std::move(view));
      }
      ++stats.samples;
      progress_->advance();
    }

    // The diffuse layer is view-independent: one solve from every viewpoint of the group.
    for (size_t o = 0; o < objects; ++o) {
      if (views[o].empty()) continue;
      const std::string& name = scene_.objects[o].name;
      std::vector<Observation> observations;
      std::vector<std::span<const glm::vec3>> targets;
      for (const ObjectView& v : views[o]) {
        observations.push_back({&v.matrix, v.target[0]});
        targets.push_back(v.target[0]);
      }
      const auto start = Clock::now();
      const SolveResult diffuse = solve_textures(context_, observations, with_range_of(solve, targets), work.warm[0][o]);
      stats.solve_seconds += seconds_since(start);
      work.warm[0][o] = diffuse.texels;
      LayerStats& ls = stats.objects[name]["diffuse"];
      ls.solves += 1;
      ls.cg_iterations += diffuse.iterations;
      for (const ObjectView& v : views[o]) {
        ls.add_errors(v.matrix, v.target[0], LeastSquares, diffuse.texels);
        write_texture(v.sample, name, "diffuse", v.matrix.texels, diffuse.texels, work.block);
      }
      if (options_.baselines) {
        const auto baseline_start = Clock::now();
        forward_diffuse(views[o], ls);
        stats.baseline_seconds += seconds_since(baseline_start);
      }
    }
    // Objects of this grid that no sample of the block sees have no chart and no texture.
    for (size_t o = 0; o < objects; ++o)
      if (!work.charts[o] && space_.stagger_of_object(o) == work.block.stagger)
        stats.unseen[scene_.objects[o].name].insert(samples.begin(), samples.end());
    return stats;
  }

  // The two baselines (docs/design.md, "Baselines"), evaluated through the same matrix as the solve.
  // The diffuse layer's forward mapping is the group's (forward_diffuse below), like its solve.
  void add_baselines(TexelIdCapture& capture, const Scene& posed, const Camera& camera, size_t o, const Chart& chart,
                     ObjectView& view, bool traced_baseline, std::map<std::string, LayerStats>& stats) {
    const TexelLayout& layout = view.matrix.texels;
    // Forward mapping reads where texels land off a bilinear matrix at display resolution.
    view.bilinear = capture.capture(posed, camera, request_for(o, chart, gpu::FilterMode::Bilinear, width_, height_));
    stats["specular"].add_errors(view.matrix, view.target[1], ForwardMapping,
                                 rgb(forward_map(view.bilinear, view.segmented[1], layout)));
    if (!traced_baseline) return;
    TextureTraceRequest trace;
    trace.object = o;
    trace.width = chart.width;
    trace.height = chart.height;
    for (const glm::vec2& uv : posed.objects[o].mesh.uvs) trace.texture_coordinates.push_back(chart.mapping.uv_to_texture * glm::vec3(uv, 1.0f));
    trace.eye = glm::vec3(glm::inverse(posed.view_matrix(camera))[3]);
    trace.samples_per_texel = options_.baseline_spp;
    trace.seed = view.sample;
    trace.threads = options_.threads;
    const TracedTexture traced = trace_into_texture(posed, trace, GoldRenderSettings());
    const Image* traced_layers[2] = {&traced.diffuse, &traced.specular};
    for (int l = 0; l < 2; ++l)
      stats[kLayers[l]].add_errors(view.matrix, view.target[l], RaytracedTexture, traced_texels(*traced_layers[l], layout));
  }

  // One view-independent forward-mapped texture from every viewpoint of the group.
  static void forward_diffuse(std::span<const ObjectView> views, LayerStats& stats) {
    std::vector<ForwardView> sources;
    for (const ObjectView& v : views) sources.push_back({&v.bilinear, &v.segmented[0]});
    const std::vector<glm::vec3> texels = rgb(forward_map(sources, views.front().matrix.texels));
    for (const ObjectView& v : views) stats.add_errors(v.matrix, v.target[0], ForwardMapping, texels);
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
        notes.push_back(fmt::format("object '{}' covers no pixel enough at {} of {} samples ({}): it has no texture there",
                                    object, list.size(), samples_.size(), format_sample_list(list)));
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
  json method_psnrs(const LayerStats& s) const {
    json psnr = json::object();
    for (int m = 0; m < kMethods; ++m) {
      if (m != LeastSquares && !options_.baselines) continue;
      const double values = m == RaytracedTexture ? s.traced_values : s.values;
      if (m == RaytracedTexture && values == 0 && s.values > 0) continue;
      const double db = values > 0 ? psnr_db(s.squared_error[m] / values) : 0.0;
      psnr[kMethodNames[m]] = std::isfinite(db) ? json(db) : json(nullptr);
    }
    return psnr;
  }

  json report_section(const GroupStats& total, size_t skipped) const {
    const double n = std::max<int64_t>(total.samples, 1);
    json objects = json::object();
    for (const auto& [object, layers] : total.objects)
      for (const auto& [layer, s] : layers) {
        objects[object][layer] = {{"psnr_db", method_psnrs(s)},
                                  {"renderings_per_sample", s.samples ? double(s.renderings) / double(s.samples) : 0.0},
                                  {"cg_iterations", s.solves ? double(s.cg_iterations) / double(s.solves) : 0.0},
                                  {"solves", s.solves},
                                  {"samples", s.samples},
                                  {"texture", {s.texture_width, s.texture_height}}};
      }
    // Pooled over every object and layer: the error of the whole inferred picture.
    LayerStats pooled;
    for (const auto& [object, layers] : total.objects)
      for (const auto& [layer, s] : layers) pooled.merge(s);
    json section = {{"samples", samples_.size()},
                    {"psnr_db", method_psnrs(pooled)},
                    {"inferred", samples_.size() - skipped},
                    {"skipped", skipped},
                    {"filter", gpu::to_string(options_.filter)},
                    {"coverage_threshold", options_.coverage_threshold},
                    {"max_texels_per_pixel", options_.max_texels_per_pixel},
                    {"tolerance", options_.tolerance},
                    {"baseline_samples_per_texel", options_.baselines ? options_.baseline_spp : 0},
                    {"seconds_per_sample",
                     {{"capture", total.capture_seconds / n}, {"solve", total.solve_seconds / n}, {"baselines", total.baseline_seconds / n}}},
                    {"objects", objects},
                    {"unseen", unseen_lists(total)},
                    {"notes", unseen_notes(total)}};
    if (options_.baselines && total.imported_samples > 0)
      section["not_applicable"] = {
          {"raytraced_texture",
           fmt::format("{} of {} samples have gold frames imported from another renderer: tracing ours into the texture "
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
