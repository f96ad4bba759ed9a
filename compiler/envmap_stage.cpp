// `rayfold-compile envmap`: for every reflector (the space's `envmap` objects) and parameter
// sample, the local and distant cube maps whose environment-mapped renders reproduce the light
// its reflection lobe gathers (docs/design.md, "Environment maps"), inferred by the engine's
// EnvironmentInference from the gold layers' reflection layers (docs/layers.md, version 2). A
// sample is the unit of work skipped when up to date; its maps and statistics are written
// before its key.

#include <algorithm>
#include <bit>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/envmap_files.h"
#include "compiler/report.h"
#include "compiler/stages.h"
#include "compiler/work_dir.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/hash.h"
#include "engine/core/log.h"
#include "engine/core/progress.h"
#include "engine/image/cube_map.h"
#include "engine/image/metrics.h"
#include "engine/infer/environment_inference.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"

namespace rayfold::compiler {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Bumped when environment-map inference changes, so earlier maps are redone rather than skipped.
constexpr int64_t kEnvmapVersion = 3;

json fit_json(const MapFit& f) { return {{"squared_error", f.squared_error}, {"values", f.values}}; }
MapFit fit_from_json(const json& j) { return {j.at("squared_error").get<double>(), j.at("values").get<double>()}; }

// One reflector's figures over the samples, as the report gives them.
struct ReflectorStats {
  int64_t samples = 0, seen = 0, rows = 0, local_rows = 0, renderings = 0, cg_iterations = 0;
  MapFit local, distant, specular;
  double capture_seconds = 0.0, solve_seconds = 0.0;
  std::optional<json> impostors;  // at the first sample that saw it

  void add_sample(const json& j) {
    ++samples;
    if (!j.value("seen", false)) return;
    ++seen;
    rows += j.at("rows").get<int64_t>();
    local_rows += j.at("local_rows").get<int64_t>();
    renderings += j.at("renderings").get<int64_t>();
    cg_iterations += j.at("cg_iterations").get<int64_t>();
    local.add(fit_from_json(j.at("local_fit")));
    distant.add(fit_from_json(j.at("distant_fit")));
    specular.add(fit_from_json(j.at("specular_fit")));
    capture_seconds += j.at("capture_seconds").get<double>();
    solve_seconds += j.at("solve_seconds").get<double>();
    if (!impostors) impostors = j.at("impostors");
  }
};

// The PSNR of a pooled fit, null where it covers nothing or has no error.
json psnr_json(const MapFit& f) {
  if (!(f.values > 0.0)) return nullptr;
  const double db = pooled_psnr_db(f.squared_error, f.values);
  return std::isfinite(db) ? json(db) : json(nullptr);
}

class EnvmapStage {
 public:
  EnvmapStage(const GlobalOptions& global, const EnvmapOptions& options)
      : options_(options),
        space_(ParameterSpace::load(options.space_file)),
        scene_(space_.load_scene()),
        context_(global.device) {
    width_ = uint32_t(space_.image().width);
    height_ = uint32_t(space_.image().height);
    camera_ = size_t(space_.camera_index());
    samples_ = samples_with_gold(space_, options.samples, options.work_dir);
    // Faces about a quarter of the image's height: a reflector's reflections fit in the pixels it
    // covers, so finer faces are texels no pixel sees.
    const uint32_t distant =
        options.face_size ? options.face_size : std::clamp(std::bit_ceil(std::max(1u, height_ / 4)), 16u, 256u);
    if (!std::has_single_bit(distant) || distant > 1024)
      throw usage_error("--face-size must be a power of two up to 1024, not {}", distant);
    settings_.distant_face_size = distant;
    settings_.local_face_size = std::max(8u, distant / 2);
    settings_.supersampling = std::max(1, space_.image().supersampling);
    settings_.tolerance = options.tolerance;
    if (!(options.pyramid_weight >= 0.0f) || !std::isfinite(options.pyramid_weight))
      throw usage_error("--pyramid-weight must be a finite number ≥ 0, not {}", options.pyramid_weight);
    settings_.pyramid_weight = options.pyramid_weight;
    scene_hash_ = hash_bytes(read_file(space_.scene_path())).hex();
  }

  int run() {
    const std::vector<EnvironmentMapObject>& reflectors = space_.environment_maps();
    std::vector<ReflectorStats> stats(reflectors.size());
    std::vector<std::string> notes;
    size_t skipped = 0;
    if (reflectors.empty()) {
      notes.push_back("the space has no reflectors (`envmap`, docs/space-format.md): no environment maps");
    } else {
      ProgressBar progress("envmap", samples_.size(), "samples");
      std::optional<EnvironmentInference> inference;
      std::vector<std::optional<ReflectorMaps>> warm(reflectors.size());
      for (size_t s : samples_) {
        const SamplePaths paths = sample_paths(options_.work_dir, s);
        const fs::path dir = paths.dir / "envmap", stats_file = dir / "stats.json", key_file = dir / "envmap.key";
        const Hash128 key = sample_key(s, read_key_file(paths.gold_key));
        json sample;
        if (is_up_to_date(stats_file, key_file, key)) {
          sample = json::parse(read_text_file(stats_file));
          ++skipped;
        } else {
          if (!inference) inference.emplace(context_, scene_, width_, height_, settings_);
          sample = run_sample(s, paths, *inference, warm);
          fs::create_directories(dir);
          write_text_file_atomic(stats_file, sample.dump(1) + "\n");
          // The key goes last: a run killed before it redoes this sample.
          write_text_file_atomic(key_file, key.hex() + "\n");
        }
        for (size_t r = 0; r < reflectors.size(); ++r)
          stats[r].add_sample(sample.at("reflectors").at(reflectors[r].object));
        for (const json& note : sample.value("notes", json::array())) notes.push_back(note.get<std::string>());
        progress.advance();
      }
      progress.finish();
      if (skipped) log::info("envmap: {} sample{} already up to date, skipped", skipped, skipped == 1 ? "" : "s");
      for (size_t r = 0; r < reflectors.size(); ++r)
        if (stats[r].seen == 0)
          notes.push_back(
              fmt::format("reflector '{}' covers no pixel enough at any sample: it has no maps", reflectors[r].object));
    }
    for (const std::string& note : notes) log::warn("envmap: {}", note);
    update_report(options_.work_dir, "envmap", report_section(stats, notes, skipped));
    return 0;
  }

 private:
  Hash128 sample_key(size_t sample, const std::string& gold_key) const {
    Hasher h;
    h.add("rayfold-envmap").add(kEnvmapVersion).add(scene_hash_).add(gold_key).add(int64_t(sample));
    h.add(int64_t{settings_.distant_face_size}).add(int64_t{settings_.local_face_size});
    h.add(double(settings_.pyramid_weight));
    h.add(int64_t{settings_.supersampling}).add(double{settings_.coverage_threshold}).add(double{settings_.tolerance});
    for (const EnvironmentMapObject& e : space_.environment_maps()) {
      h.add(e.object);
      for (const std::string& near : e.near) h.add(near);
    }
    return h.finish();
  }

  json run_sample(size_t s, const SamplePaths& paths, EnvironmentInference& inference,
                  std::vector<std::optional<ReflectorMaps>>& warm) {
    const GoldLayers gold = read_gold_layers(paths.gold);
    if (gold.width != int(width_) || gold.height != int(height_))
      throw bad_input("gold layers are {}x{}, the space asks for {}x{}", gold.width, gold.height, width_, height_)
          .in_file(paths.gold.string());
    Scene posed = scene_;
    space_.apply(posed, s);
    const Camera& camera = posed.cameras[camera_];
    json sample = {{"sample", s}, {"reflectors", json::object()}, {"notes", json::array()}};
    const fs::path dir = paths.dir / "envmap";
    const std::vector<EnvironmentMapObject>& reflectors = space_.environment_maps();
    for (size_t r = 0; r < reflectors.size(); ++r) {
      const EnvironmentMapObject& e = reflectors[r];
      json& out = sample["reflectors"][e.object];
      out = {{"seen", false}};
      for (const char* layer : {"local", "distant"}) fs::remove(dir / fmt::format("{}.{}.exr", e.object, layer));
      const ObjectLayers* object = gold.find(e.object);
      if (!object) throw bad_input("gold layers have no object '{}'", e.object).in_file(paths.gold.string());
      const ReflectionLayers* reflection = gold.find_reflection(e.object);
      if (!reflection) {
        sample["notes"].push_back(
            fmt::format("sample {}: the gold layers have no reflection layers for '{}' (version 1, or the plain "
                        "import layout): no maps",
                        s, e.object));
        warm[r].reset();
        continue;
      }
      const ReflectorImpostors impostors = fit_reflector_impostors(posed, size_t(e.index), e.near_indices);
      const std::optional<ReflectorMaps> maps =
          inference.infer(size_t(e.index), posed, camera,
                          {object->coverage, object->specular, reflection->fresnel, reflection->local,
                           reflection->distant},
                          impostors, /*split_hull=*/e.near.empty(), warm[r] ? &*warm[r] : nullptr);
      if (!maps) {
        warm[r].reset();
        continue;
      }
      fs::create_directories(dir);
      write_map(dir / fmt::format("{}.distant.exr", e.object), maps->distant_layout, maps->distant, e.object, "distant",
                s, impostors.distant);
      if (!maps->local.empty())
        write_local(dir / fmt::format("{}.local.exr", e.object), *maps, e.object, s, impostors.local);
      out = {{"seen", true},
             {"rows", maps->rows},
             {"local_rows", maps->local_rows},
             {"renderings", maps->renderings},
             {"cg_iterations", maps->cg_iterations},
             {"local_fit", fit_json(maps->local_fit)},
             {"distant_fit", fit_json(maps->distant_fit)},
             {"specular_fit", fit_json(maps->specular_fit)},
             {"capture_seconds", maps->capture_seconds},
             {"solve_seconds", maps->solve_seconds},
             {"local_split", !maps->local.empty()},
             {"impostors", {{"local", impostor_json(impostors.local)}, {"distant", impostor_json(impostors.distant)}}}};
      warm[r] = std::move(*maps);
    }
    return sample;
  }

  static std::vector<Image> cube_levels(const TexelLayout& layout, const std::function<glm::vec4(size_t)>& texel) {
    std::vector<Image> levels;
    for (uint32_t m = 0; m < layout.levels; ++m) {
      const uint32_t n = layout.level_width(m);
      Image level(int(n), int(kCubeFaces * n));
      for (size_t i = 0; i < level.pixel_count(); ++i) level.pixels()[i] = texel(layout.level_offset[m] + i);
      levels.push_back(std::move(level));
    }
    return levels;
  }

  static std::map<std::string, std::string> map_attributes(const std::string& object, const char* layer, size_t s,
                                                           const Impostor& impostor) {
    return {{"object", object},
            {"layer", layer},
            {"sample", std::to_string(s)},
            {"impostor", impostor_json(impostor).dump()}};
  }

  static void write_map(const fs::path& path, const TexelLayout& layout, const std::vector<glm::vec3>& texels,
                        const std::string& object, const char* layer, size_t s, const Impostor& impostor) {
    CubeMapExr file;
    file.levels = cube_levels(layout, [&](size_t c) { return glm::vec4(texels[c], 1.0f); });
    file.attributes = map_attributes(object, layer, s, impostor);
    write_cube_map_exr(path, file);
  }

  static void write_local(const fs::path& path, const ReflectorMaps& maps, const std::string& object, size_t s,
                          const Impostor& impostor) {
    CubeMapExr file;
    file.levels = cube_levels(maps.local_layout, [&](size_t c) { return maps.local[c]; });
    file.attributes = map_attributes(object, "local", s, impostor);
    write_cube_map_exr(path, file, /*write_alpha=*/true);
  }

  json report_section(const std::vector<ReflectorStats>& stats, const std::vector<std::string>& notes,
                      size_t skipped) const {
    json reflectors = json::object();
    const std::vector<EnvironmentMapObject>& list = space_.environment_maps();
    // The specular layer's least-squares texture, where infer ran: the figure the maps replace.
    const json report = read_report(options_.work_dir);
    for (size_t r = 0; r < list.size(); ++r) {
      const ReflectorStats& s = stats[r];
      json near = json::array();
      for (const std::string& n : list[r].near) near.push_back(n);
      json entry = {{"samples", s.samples},
                    {"seen_samples", s.seen},
                    {"near", near},
                    {"rows", s.rows},
                    {"local_rows", s.local_rows},
                    {"hull_split", list[r].near.empty()},
                    {"face_size", {{"local", settings_.local_face_size}, {"distant", settings_.distant_face_size}}},
                    {"psnr_db",
                     {{"local", psnr_json(s.local)},
                      {"distant", psnr_json(s.distant)},
                      {"specular_from_maps", psnr_json(s.specular)}}},
                    {"renderings", s.renderings},
                    {"cg_iterations", s.cg_iterations},
                    {"capture_seconds", s.capture_seconds},
                    {"solve_seconds", s.solve_seconds}};
      if (s.impostors) entry["impostors"] = *s.impostors;
      const json* texture = nullptr;
      if (report.contains("infer") && report["infer"].contains("objects") &&
          report["infer"]["objects"].contains(list[r].object))
        texture = &report["infer"]["objects"][list[r].object];
      if (texture && texture->contains("specular"))
        entry["specular_texture_psnr_db"] = (*texture)["specular"]["psnr_db"].value("least_squares", json(nullptr));
      reflectors[list[r].object] = entry;
    }
    return {{"samples", samples_.size()}, {"skipped", skipped}, {"reflectors", reflectors}, {"notes", notes}};
  }

  const EnvmapOptions& options_;
  ParameterSpace space_;
  Scene scene_;
  gpu::Context context_;
  uint32_t width_ = 0, height_ = 0;
  size_t camera_ = 0;
  std::vector<size_t> samples_;
  EnvironmentInferenceSettings settings_;
  std::string scene_hash_;
};

}  // namespace

int run_envmap(const GlobalOptions& global, const EnvmapOptions& options) { return EnvmapStage(global, options).run(); }

}  // namespace rayfold::compiler
