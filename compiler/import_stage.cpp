// `rayfold-compile import`: layered EXRs rendered elsewhere → DIR/samples/<i>/gold.exr, the
// same gold layers our own renderer writes (docs/layers.md describes both source layouts).

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "compiler/report.h"
#include "compiler/stages.h"
#include "compiler/work_dir.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/hash.h"
#include "engine/core/log.h"
#include "engine/core/progress.h"
#include "engine/image/cryptomatte.h"
#include "engine/image/exr.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"

namespace rayfold::compiler {
namespace {

namespace fs = std::filesystem;

// Coverage is a fraction of the pixel, so the objects' coverages may exceed 1 only by the
// source renderer's rounding; beyond this the masks overlap and the file is wrong.
constexpr float kCoverageSumTolerance = 1e-2f;

// Bumped when the conversion changes, so earlier imports are redone rather than skipped
// (2: reflectors' layers from Cycles' glossy passes).
constexpr int64_t kImportVersion = 2;

struct SourceSample {
  size_t index = 0;
  fs::path file;
};

// What every sample's conversion shares: the scene's object names, the space's image size, and
// the warnings already given, so a problem common to all files is reported once.
struct ImportContext {
  std::vector<std::string> names;
  std::vector<bool> reflector;  // per object: the space's environment-map objects
  ImageSettings image;
  std::set<std::string> warned;
};

// A Blender multi-layer EXR names channels "<view layer>.<pass>.<channel>"; the one view layer
// whose Combined pass is present is the one to import.
std::optional<std::string> cycles_view_layer(const ExrPart& part) {
  std::vector<std::string> layers;
  for (const ExrChannel& c : part.channels) {
    constexpr std::string_view suffix = ".Combined.R";
    if (c.name.size() > suffix.size() && c.name.ends_with(suffix))
      layers.push_back(c.name.substr(0, c.name.size() - suffix.size()));
  }
  if (layers.empty()) return std::nullopt;
  if (layers.size() > 1)
    throw bad_input("EXR has several view layers ({}); render or export one per file", fmt::join(layers, ", "));
  return layers[0];
}

Image require_layer(const ExrPart& part, const std::string& prefix, std::string_view letters, std::string_view hint) {
  for (char letter : letters)
    if (!part.find_channel(prefix + "." + letter))
      throw bad_input("EXR has no channel '{}.{}'{}", prefix, letter, hint);
  return part.layer_rgba(prefix, letters);
}

// One pixel layer's RGB is given (or derived) for every pixel; alpha is kept at 1.
glm::vec4 rgb(glm::vec4 v) { return {v.r, v.g, v.b, 1.0f}; }

// Scales each pixel's coverages so they sum to at most 1 (the source's rounding aside, they
// already do), refusing overlapping masks; returns the per-pixel scale applied.
std::vector<float> normalize_coverage(std::vector<Image>& coverage, const std::vector<std::string>& names, int width) {
  const size_t pixels = coverage.empty() ? 0 : coverage[0].pixel_count();
  std::vector<float> scale(pixels, 1.0f);
  for (size_t i = 0; i < pixels; ++i) {
    float sum = 0.0f;
    for (size_t o = 0; o < coverage.size(); ++o) {
      const float value = coverage[o].pixels()[i].r;
      if (value < 0.0f)
        throw bad_input("coverage is negative ({}) at pixel ({}, {})", value, i % static_cast<size_t>(width),
                        i / static_cast<size_t>(width))
            .for_object(names[o]);
      sum += value;
    }
    if (sum > 1.0f + kCoverageSumTolerance)
      throw bad_input("object coverages sum to {:.4f} at pixel ({}, {}); masks must not overlap", sum,
                      i % static_cast<size_t>(width), i / static_cast<size_t>(width));
    if (sum > 1.0f) {
      scale[i] = 1.0f / sum;
      for (Image& c : coverage) c.pixels()[i] *= scale[i];
    }
  }
  return scale;
}

// Blender Cycles: coverage from the object Cryptomatte; diffuse light = (DiffDir + DiffInd) ×
// DiffCol and everything else in Combined (glossy, transmission, emission) is specular. Passes
// are per pixel, not per object, so each object gets its coverage's share of the pixel's light.
// A reflector's Fresnel factor is GlossCol and its incident light (GlossDir + GlossInd) / GlossCol,
// all of it distant: Cycles' passes cannot tell what a reflected ray hit first.
GoldLayers import_cycles(const ExrPart& part, const std::string& view, ImportContext& context) {
  const std::vector<std::string>& names = context.names;
  if (!has_cryptomatte(part))
    throw bad_input("EXR has no Cryptomatte; Cycles imports need View Layer > Passes > Cryptomatte > Object");
  const Cryptomatte cryptomatte = find_cryptomatte(part);
  for (const std::string& name : cryptomatte.mismatched_names)
    if (context.warned.insert("manifest:" + name).second)
      log::warn("Cryptomatte manifest id of '{}' is not MurmurHash3 of its name; trusting the manifest", name);

  const std::string passes_hint =
      " (Cycles imports need the Combined pass and View Layer > Passes > Light > Diffuse Direct, Indirect and Color)";
  const Image combined = require_layer(part, view + ".Combined", "RGBA", passes_hint);
  const Image diffuse_direct = require_layer(part, view + ".DiffDir", "RGB", passes_hint);
  const Image diffuse_indirect = require_layer(part, view + ".DiffInd", "RGB", passes_hint);
  const Image diffuse_color = require_layer(part, view + ".DiffCol", "RGB", passes_hint);
  std::vector<Image> coverage = decode_cryptomatte_coverage(part, cryptomatte, names);
  normalize_coverage(coverage, names, part.width);
  const bool reflections =
      std::find(context.reflector.begin(), context.reflector.end(), true) != context.reflector.end();
  std::optional<Image> gloss_direct, gloss_indirect, gloss_color;
  if (reflections) {
    const std::string gloss_hint =
        " (the space's environment-map objects need View Layer > Passes > Light > Glossy Direct, Indirect and Color)";
    gloss_direct = require_layer(part, view + ".GlossDir", "RGB", gloss_hint);
    gloss_indirect = require_layer(part, view + ".GlossInd", "RGB", gloss_hint);
    gloss_color = require_layer(part, view + ".GlossCol", "RGB", gloss_hint);
  }

  GoldLayers layers;
  layers.width = part.width;
  layers.height = part.height;
  layers.combined = combined;
  layers.background = Image(part.width, part.height);
  for (size_t o = 0; o < names.size(); ++o) {
    layers.objects.push_back(ObjectLayers{.name = names[o],
                                          .coverage = std::move(coverage[o]),
                                          .diffuse = Image(part.width, part.height),
                                          .specular = Image(part.width, part.height)});
    if (context.reflector[o])
      layers.reflections.push_back(ReflectionLayers{.object = names[o],
                                                    .fresnel = Image(part.width, part.height),
                                                    .local = Image(),
                                                    .distant = Image(part.width, part.height)});
  }
  for (size_t i = 0; i < combined.pixel_count(); ++i) {
    const glm::vec4 total = rgb(combined.pixels()[i]);
    const glm::vec4 diffuse =
        rgb((diffuse_direct.pixels()[i] + diffuse_indirect.pixels()[i]) * diffuse_color.pixels()[i]);
    const glm::vec4 specular = rgb(total - diffuse);
    glm::vec4 fresnel(0.0f, 0.0f, 0.0f, 1.0f), incident(0.0f, 0.0f, 0.0f, 1.0f);
    if (reflections) {
      // Cycles divides its light passes by their colour the same way (a black colour: no light).
      fresnel = rgb(gloss_color->pixels()[i]);
      const glm::vec4 gathered = gloss_direct->pixels()[i] + gloss_indirect->pixels()[i];
      for (int c = 0; c < 3; ++c) incident[c] = fresnel[c] > 0.0f ? gathered[c] / fresnel[c] : 0.0f;
    }
    float covered = 0.0f;
    size_t reflection = 0;
    for (size_t o = 0; o < layers.objects.size(); ++o) {
      ObjectLayers& object = layers.objects[o];
      const float c = object.coverage.pixels()[i].r;
      object.diffuse.pixels()[i] = rgb(c * diffuse);
      object.specular.pixels()[i] = rgb(c * specular);
      if (context.reflector[o]) {
        layers.reflections[reflection].fresnel.pixels()[i] = rgb(c * fresnel);
        layers.reflections[reflection].distant.pixels()[i] = rgb(c * incident);
        ++reflection;
      }
      covered += c;
    }
    layers.background.pixels()[i] = rgb(glm::max(total * (1.0f - covered), glm::vec4(0.0f)));
  }
  layers.attributes = {{"source_layout", "cycles"}, {"cryptomatte", cryptomatte.layer}, {"view_layer", view}};
  return layers;
}

// The plain layout: combined.{R,G,B[,A]}, <object>.mask.Y per object, optional premultiplied
// <object>.diffuse / <object>.specular and background (docs/layers.md has the rules).
GoldLayers import_plain(const ExrPart& part, const std::vector<std::string>& names) {
  const auto has_any = [&](const std::string& prefix, std::string_view letters) {
    return std::any_of(letters.begin(), letters.end(),
                       [&](char l) { return part.find_channel(prefix + "." + l) != nullptr; });
  };
  const auto optional_rgb = [&](const std::string& prefix) -> std::optional<Image> {
    if (!has_any(prefix, "RGB")) return std::nullopt;
    return require_layer(part, prefix, "RGB", " (a plain layer has all of R, G, B or none)");
  };
  Image combined = require_layer(part, "combined", "RGB", "");
  if (part.find_channel("combined.A")) combined = part.layer_rgba("combined", "RGBA");

  std::vector<Image> coverage;
  for (const std::string& name : names) {
    if (!part.find_channel(name + ".mask.Y"))
      throw bad_input("EXR has no channel '{}.mask.Y' for scene object '{}'", name, name).for_object(name);
    coverage.push_back(part.layer_rgba(name + ".mask", "Y"));
  }
  const std::vector<float> scale = normalize_coverage(coverage, names, part.width);

  GoldLayers layers;
  layers.width = part.width;
  layers.height = part.height;
  layers.combined = combined;
  layers.background = Image(part.width, part.height);
  for (size_t o = 0; o < names.size(); ++o) {
    std::optional<Image> diffuse = optional_rgb(names[o] + ".diffuse");
    std::optional<Image> specular = optional_rgb(names[o] + ".specular");
    ObjectLayers& object = layers.objects.emplace_back(ObjectLayers{.name = names[o],
                                                                    .coverage = std::move(coverage[o]),
                                                                    .diffuse = Image(part.width, part.height),
                                                                    .specular = Image(part.width, part.height)});
    for (size_t i = 0; i < combined.pixel_count(); ++i) {
      // What this object contributes to the pixel; a given layer keeps its value (rescaled with
      // its mask), a missing one is the rest of that contribution, and with neither it is all
      // diffuse, the layer that does not change with the view.
      const glm::vec4 share = rgb(object.coverage.pixels()[i].r * combined.pixels()[i]);
      const glm::vec4 d = diffuse    ? rgb(scale[i] * diffuse->pixels()[i])
                          : specular ? rgb(share - scale[i] * specular->pixels()[i])
                                     : share;
      const glm::vec4 s = specular ? rgb(scale[i] * specular->pixels()[i]) : rgb(share - d);
      object.diffuse.pixels()[i] = d;
      object.specular.pixels()[i] = s;
    }
  }
  const std::optional<Image> background = optional_rgb("background");
  for (size_t i = 0; i < combined.pixel_count(); ++i) {
    glm::vec4 rest = rgb(combined.pixels()[i]);
    for (const ObjectLayers& o : layers.objects) rest -= o.diffuse.pixels()[i] + o.specular.pixels()[i];
    layers.background.pixels()[i] = background ? rgb(background->pixels()[i]) : rgb(glm::max(rest, glm::vec4(0.0f)));
  }
  layers.attributes = {{"source_layout", "plain"}};
  return layers;
}

// The skip key: the source's bytes and everything else the conversion depends on.
Hash128 import_key(const fs::path& file, const ImportContext& context, int width, int height) {
  Hasher hasher;
  hasher.add("rayfold-import").add(kImportVersion).add(hash_bytes(read_file(file)).hex());
  hasher.add(static_cast<int64_t>(width)).add(static_cast<int64_t>(height));
  for (size_t o = 0; o < context.names.size(); ++o) hasher.add(context.names[o]).add(int64_t{context.reflector[o]});
  return hasher.finish();
}

GoldLayers import_sample(const SourceSample& source, const Hash128& key, ImportContext& context) {
  const ImageSettings& image = context.image;
  try {
    if (!fs::is_regular_file(source.file)) throw bad_input("no EXR for this sample");
    const ExrFile file = read_exr(source.file);
    if (file.parts.size() != 1) throw bad_input("expected a single-part EXR, not {} parts", file.parts.size());
    const ExrPart& part = file.parts[0];
    if (part.width != image.width || part.height != image.height)
      throw bad_input("image is {}x{}, but the space's image is {}x{}", part.width, part.height, image.width,
                      image.height);
    GoldLayers layers;
    if (const std::optional<std::string> view = cycles_view_layer(part)) {
      layers = import_cycles(part, *view, context);
    } else if (part.find_channel("combined.R")) {
      layers = import_plain(part, context.names);
    } else {
      throw bad_input(
          "not a layout import knows: expected Blender Cycles passes ('<view layer>.Combined.R' and a Cryptomatte) or "
          "the plain layout ('combined.R' and '<object>.mask.Y'; docs/layers.md)");
    }
    layers.attributes["renderer"] = "import";
    layers.attributes["source"] = source.file.string();
    layers.attributes["sample"] = std::to_string(source.index);
    layers.attributes["key"] = key.hex();
    return layers;
  } catch (Error& e) {
    throw e.in_file(source.file.string()).at_sample(static_cast<int64_t>(source.index));
  }
}

}  // namespace

int run_import(const ImportOptions& options) {
  ParameterSpace space = ParameterSpace::load(options.space_file);
  const Scene scene = space.load_scene();
  std::vector<size_t> indices;
  if (options.samples.empty()) {
    for (size_t i = 0; i < space.sample_count(); ++i) indices.push_back(i);
  } else {
    indices = parse_sample_list(options.samples, space.sample_count());
  }
  ImportContext context{.names = {}, .reflector = {}, .image = space.image(), .warned = {}};
  for (const Object& object : scene.objects) context.names.push_back(object.name);
  context.reflector.assign(scene.objects.size(), false);
  for (const EnvironmentMapObject& e : space.environment_maps()) context.reflector[size_t(e.index)] = true;
  const int width = space.image().width, height = space.image().height;

  std::vector<SourceSample> sources;
  for (size_t index : indices) {
    std::string name;
    try {
      name = fmt::format(fmt::runtime(options.pattern), index);
    } catch (const fmt::format_error& e) {
      throw usage_error("--pattern '{}' does not format a sample number: {}", options.pattern, e.what());
    }
    sources.push_back({index, options.from_dir / name});
  }

  // Samples whose source and settings are unchanged since the last import are skipped.
  std::vector<Hash128> keys;
  std::vector<bool> up_to_date;
  for (const SourceSample& source : sources) {
    keys.push_back(fs::is_regular_file(source.file) ? import_key(source.file, context, width, height) : Hash128{});
    const SamplePaths paths = sample_paths(options.work_dir, source.index);
    up_to_date.push_back(fs::is_regular_file(source.file) && is_up_to_date(paths.gold, paths.gold_key, keys.back()));
  }

  // Every other sample is converted once before anything is written, so a bad file anywhere
  // leaves the work directory as it was. Silently: a failure prints its one line and no more.
  std::set<std::string> layouts;
  for (size_t k = 0; k < sources.size(); ++k)
    if (!up_to_date[k]) layouts.insert(import_sample(sources[k], keys[k], context).attributes.at("source_layout"));

  size_t skipped = 0;
  ProgressBar importing("import", sources.size(), "samples");
  for (size_t k = 0; k < sources.size(); ++k) {
    if (up_to_date[k]) {
      ++skipped;
    } else {
      const GoldLayers layers = import_sample(sources[k], keys[k], context);
      const SamplePaths paths = sample_paths(options.work_dir, sources[k].index);
      fs::create_directories(paths.dir);
      write_gold_layers(paths.gold, layers);
      // The key goes last: a run killed between the two writes imports this sample again.
      write_text_file_atomic(paths.gold_key, keys[k].hex() + "\n");
    }
    importing.advance();
  }
  importing.finish();
  if (skipped) log::info("import: {} sample{} already up to date, skipped", skipped, skipped == 1 ? "" : "s");

  nlohmann::json section = {{"samples", sources.size()}, {"imported", sources.size() - skipped}, {"skipped", skipped}};
  if (layouts.size() == 1) {
    section["layout"] = *layouts.begin();
  } else if (layouts.size() > 1) {
    section["layout"] = "mixed";
  } else if (const nlohmann::json previous = read_report(options.work_dir); previous.contains("import")) {
    section["layout"] = previous["import"].value("layout", "");  // all skipped: as the run that imported them
  }
  // Reflectors get their incident light from Cycles' glossy passes, which cannot say what a
  // reflected ray hit first: no local layer, all of it distant (docs/layers.md).
  if (!space.environment_maps().empty()) {
    nlohmann::json reflectors = nlohmann::json::array();
    for (const EnvironmentMapObject& e : space.environment_maps()) reflectors.push_back(e.object);
    section["reflectors"] = reflectors;
    const bool cycles = section.value("layout", "") == "cycles";
    section["reflection_split"] = cycles ? "distant" : "none";
    section["notes"] = nlohmann::json::array(
        {cycles ? "the local split is unavailable: Cycles' glossy passes give each reflector one incident layer"
                : "the plain layout carries no reflection layers: the reflectors get no environment maps"});
  }
  update_report(options.work_dir, "import", section);
  return 0;
}

}  // namespace rayfold::compiler
