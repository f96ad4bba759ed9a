// rayfold-bench-envmap: how well a reflector is played back where the compiler never looked
// (docs/benchmarks.md, "Environment maps off the path"). The space is compiled (`all`, resumed
// in the bench's work directory) into two near-lossless packs, one with the reflector's maps and
// one with its specular texture; then at test viewpoints — sampled views, views halfway between
// two sampled ones, and sampled views raised 10° above the orbit — a fresh gold render is the
// reference for the reflector's pixels as four methods draw them:
//
//   layered   its local and distant maps of the nearest sample, as the player draws them
//   single    one map fitted to all its incident light (local over distant), the distant impostor
//   texture   its diffuse + specular textures of the nearest sample (what a texture freezes)
//   probe     one static cube map path traced at the map origin without the reflector, looked up
//             through the distant box (a parallax-corrected probe, as game engines ship them);
//             one per light sample, so only the viewpoint is held fixed
//
// The maps' and probe's Fresnel factor and the diffuse texture are the same in all map methods.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "engine/codec/content_raster.h"
#include "engine/codec/rfpack.h"
#include "engine/codec/texture_decoder.h"
#include "engine/core/command_line.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/core/program.h"
#include "engine/core/timing.h"
#include "engine/gpu/context.h"
#include "engine/image/color.h"
#include "engine/image/cube_map.h"
#include "engine/image/metrics.h"
#include "engine/infer/environment_inference.h"
#include "engine/scene/impostor.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"
#include "engine/trace/gold_renderer.h"
#include "tests/bench/bench_commands.h"

namespace rayfold {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct BenchOptions {
  fs::path space;
  std::string reflector;  // default: the space's first
  int views = 2;          // test view indices along the orbit
  double tilt_deg = 10.0;
  uint32_t probe_size = 64;
  double ratio = 3.0;  // the packs' target: near-lossless, so the figures are the methods'
  std::optional<int> spp;
  int reference_spp_factor = 4;
  std::optional<float> pyramid_weight;  // passed to `all` (the maps' smoothness)  // the fresh gold renders take this
                                        // many times the space's samples
  fs::path work = "bench-work/envmap";
  fs::path out = "bench-results/envmap.json";
};

const char* const kMethods[] = {"layered", "single", "texture", "probe", "layered_uncoded"};
constexpr int kMethodCount = 5;

GoldRenderSettings gold_settings(const ParameterSpace& space, const BenchOptions& o) {
  GoldRenderSettings s;
  s.width = space.image().width;
  s.height = space.image().height;
  s.samples_per_pixel = o.spp.value_or(space.samples_per_pixel());
  const RenderQuality& q = space.render_quality();
  s.clamp_direct = float(q.clamp_direct);
  s.clamp_indirect = float(q.clamp_indirect);
  s.noise_threshold = float(q.noise_threshold);
  s.min_samples = std::min(q.min_samples, s.samples_per_pixel);
  for (const EnvironmentMapObject& e : space.environment_maps())
    s.reflectors.push_back(ReflectorSettings{.object = e.index, .near = e.near_indices});
  return s;
}

// The camera node set to `world` (the node's parent kept), and the world transforms updated.
void place_camera(Scene& scene, const Camera& camera, const glm::mat4& world) {
  Node& node = scene.nodes.at(size_t(camera.node));
  node.matrix = node.parent < 0 ? world : glm::inverse(scene.nodes[size_t(node.parent)].world) * world;
  scene.update_world_transforms();
}

// The camera raised by `degrees` above the orbit: rotated about the orbit's centre, around the
// horizontal axis perpendicular to the direction to the camera, so it still looks at the centre.
void raise_camera(Scene& scene, const Camera& camera, const Dimension& orbit, double degrees) {
  const glm::mat4 world = scene.nodes.at(size_t(camera.node)).world;
  const glm::vec3 p(world[3]), a = glm::normalize(orbit.axis);
  glm::vec3 r = p - orbit.center;
  r -= a * glm::dot(a, r);
  if (glm::length(r) < 1e-6f) throw bad_input("the camera sits on the orbit's axis: it cannot be raised");
  const glm::vec3 k = glm::normalize(glm::cross(a, r));  // rotating by −θ about k moves p toward +a
  const glm::mat4 turn = glm::translate(glm::mat4(1.0f), orbit.center) *
                         glm::rotate(glm::mat4(1.0f), float(-degrees * std::numbers::pi / 180.0), k) *
                         glm::translate(glm::mat4(1.0f), -orbit.center);
  place_camera(scene, camera, turn * world);
}

// PSNR (peak 255) over the pixels the mask holds, of 8-bit display frames.
double masked_psnr(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, const std::vector<bool>& mask,
                   double* sse_out = nullptr, double* values_out = nullptr) {
  double sse = 0, values = 0;
  for (size_t p = 0; p < mask.size(); ++p) {
    if (!mask[p]) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = double(a[p * 3 + size_t(c)]) - double(b[p * 3 + size_t(c)]);
      sse += d * d;
    }
    values += 3;
  }
  if (sse_out) *sse_out += sse;
  if (values_out) *values_out += values;
  return pooled_psnr_db(sse, values, 255.0);
}

// A static cube map of the scene without the reflector, path traced from `origin`: each face a
// 90° render, each texel the bilinear sample of its face's render along its direction; the
// coarser levels by 2 × 2 averages.
std::vector<Image> render_probe(const Scene& posed, size_t reflector, const glm::vec3& origin, uint32_t size,
                                GoldRenderSettings settings) {
  Scene scene = posed;
  scene.objects.erase(scene.objects.begin() + std::ptrdiff_t(reflector));
  settings.width = settings.height = int(size);
  settings.reflectors.clear();
  Node node;
  node.name = "probe";
  scene.nodes.push_back(node);
  const int node_index = int(scene.nodes.size() - 1);
  Camera camera;
  camera.node = node_index;
  camera.yfov = float(std::numbers::pi / 2);
  camera.aspect_ratio = 1.0f;
  camera.znear = 1e-3f;
  Image level0(int(size), int(kCubeFaces * size));
  for (uint32_t f = 0; f < kCubeFaces; ++f) {
    const glm::vec3 forward(cube_face_normal(f));
    const glm::vec3 up = std::abs(forward.y) > 0.5f ? glm::vec3(0, 0, 1) : glm::vec3(0, 1, 0);
    const glm::vec3 z = -forward, x = glm::normalize(glm::cross(up, z)), y = glm::cross(z, x);
    glm::mat4 world(1.0f);
    world[0] = glm::vec4(x, 0), world[1] = glm::vec4(y, 0), world[2] = glm::vec4(z, 0), world[3] = glm::vec4(origin, 1);
    scene.nodes[size_t(node_index)].matrix = world;
    scene.update_world_transforms();
    settings.seed = 1000 + f;
    const Image face = render_gold(scene, camera, settings).combined;
    for (uint32_t ty = 0; ty < size; ++ty)
      for (uint32_t tx = 0; tx < size; ++tx) {
        const double a = (tx + 0.5) / size * 2.0 - 1.0, b = (ty + 0.5) / size * 2.0 - 1.0;
        const glm::vec3 d(glm::normalize(cube_face_point(f, a, b)));
        const float depth = -glm::dot(d, z);
        const float u = glm::dot(d, x) / depth, v = glm::dot(d, y) / depth;
        const float px = (u + 1.0f) * 0.5f * float(size) - 0.5f, py = (1.0f - v) * 0.5f * float(size) - 0.5f;
        const int x0 = std::clamp(int(std::floor(px)), 0, int(size) - 1),
                  y0 = std::clamp(int(std::floor(py)), 0, int(size) - 1);
        const int x1 = std::min(x0 + 1, int(size) - 1), y1 = std::min(y0 + 1, int(size) - 1);
        const float fx = std::clamp(px - float(x0), 0.0f, 1.0f), fy = std::clamp(py - float(y0), 0.0f, 1.0f);
        const glm::vec4 c = (1 - fy) * ((1 - fx) * face.at(x0, y0) + fx * face.at(x1, y0)) +
                            fy * ((1 - fx) * face.at(x0, y1) + fx * face.at(x1, y1));
        level0.at(int(tx), int(f * size + ty)) = glm::vec4(glm::vec3(c), 1.0f);
      }
  }
  std::vector<Image> levels{level0};
  for (uint32_t n = size / 2; n >= 1; n /= 2) {
    const Image& fine = levels.back();
    Image coarse(int(n), int(kCubeFaces * n));
    for (int y = 0; y < coarse.height(); ++y)
      for (int x = 0; x < coarse.width(); ++x)
        coarse.at(x, y) = 0.25f * (fine.at(2 * x, 2 * y) + fine.at(2 * x + 1, 2 * y) + fine.at(2 * x, 2 * y + 1) +
                                   fine.at(2 * x + 1, 2 * y + 1));
    levels.push_back(std::move(coarse));
  }
  return levels;
}

// One map fitted to all the reflector's incident light at a sample (the single-layer PEM): the
// gold local layer composited over the distant one, fitted as the distant map alone.
std::optional<std::vector<Image>> single_layer_map(gpu::Context& context, const Scene& scene,
                                                   const ParameterSpace& space, const fs::path& work, size_t sample,
                                                   const EnvironmentMapObject& e, uint32_t face_size,
                                                   float pyramid_weight) {
  const GoldLayers gold = read_gold_layers(work / "samples" / std::to_string(sample) / "gold.exr");
  const ObjectLayers* object = gold.find(e.object);
  const ReflectionLayers* reflection = gold.find_reflection(e.object);
  if (!object || !reflection || reflection->local.empty()) return std::nullopt;
  Image total = reflection->distant;
  for (size_t p = 0; p < total.pixel_count(); ++p) {
    const float c = object->coverage.pixels()[p].r;
    const glm::vec4 l = reflection->local.pixels()[p];
    const float beyond = c > 0.0f ? std::clamp(1.0f - l.a / c, 0.0f, 1.0f) : 0.0f;
    total.pixels()[p] = glm::vec4(glm::vec3(l) + beyond * glm::vec3(reflection->distant.pixels()[p]), 1.0f);
  }
  Scene posed = scene;
  space.apply(posed, sample);
  EnvironmentInferenceSettings settings;
  settings.distant_face_size = face_size;
  settings.local_face_size = std::max(8u, face_size / 2);
  settings.supersampling = std::max(1, space.image().supersampling);
  settings.pyramid_weight = pyramid_weight;
  EnvironmentInference inference(context, scene, uint32_t(gold.width), uint32_t(gold.height), settings);
  const Image none;
  const std::optional<ReflectorMaps> maps =
      inference.infer(size_t(e.index), posed, posed.cameras[size_t(space.camera_index())],
                      {object->coverage, object->specular, reflection->fresnel, none, total},
                      fit_reflector_impostors(posed, size_t(e.index), e.near_indices), false);
  if (!maps) return std::nullopt;
  std::vector<Image> levels;
  for (uint32_t m = 0; m < maps->distant_layout.levels; ++m) {
    const uint32_t n = maps->distant_layout.level_width(m);
    Image level(int(n), int(kCubeFaces * n));
    for (size_t i = 0; i < level.pixel_count(); ++i)
      level.pixels()[i] = glm::vec4(maps->distant[maps->distant_layout.level_offset[m] + i], 1.0f);
    levels.push_back(std::move(level));
  }
  return levels;
}

int bench(const BenchOptions& o, const cli::CommonOptions& common) {
  const auto start = Clock::now();
  fs::create_directories(o.work);
  const std::string compile = (executable_directory() / "rayfold-compile").string();
  const fs::path maps_pack = o.work / "maps.rfpack", textures_pack = o.work / "textures.rfpack";
  const std::string ratio = fmt::format("{}", o.ratio);
  const std::string spp = (o.spp ? fmt::format(" --spp {}", *o.spp) : "") +
                          (o.pyramid_weight ? fmt::format(" --pyramid-weight {}", *o.pyramid_weight) : "");
  shell::run(fmt::format("{} all {} --work {} -o {} --ratio {} --no-evaluate", compile, shell::quoted(o.space),
                         shell::quoted(o.work), shell::quoted(maps_pack), ratio) +
             spp);
  shell::run(fmt::format("{} encode {} --work {} -o {} --ratio {} --no-evaluate --no-envmaps", compile,
                         shell::quoted(o.space), shell::quoted(o.work), shell::quoted(textures_pack), ratio));

  ParameterSpace space = ParameterSpace::load(o.space);
  const Scene scene = space.load_scene();
  const std::vector<EnvironmentMapObject>& reflectors = space.environment_maps();
  if (reflectors.empty()) throw bad_input("the space has no reflector").in_file(o.space.string());
  const auto found = std::find_if(reflectors.begin(), reflectors.end(), [&](const EnvironmentMapObject& e) {
    return o.reflector.empty() || e.object == o.reflector;
  });
  if (found == reflectors.end()) throw usage_error("'{}' is not a reflector of the space", o.reflector);
  const EnvironmentMapObject& e = *found;
  const uint32_t r = uint32_t(e.index);
  const std::vector<Dimension>& dims = space.dimensions();
  const auto orbit =
      std::find_if(dims.begin(), dims.end(), [](const Dimension& d) { return d.kind == DimensionKind::CameraOrbit; });
  if (orbit == dims.end() || orbit->samples < 2)
    throw bad_input("the space has no camera orbit of two samples or more").in_file(o.space.string());
  const size_t orbit_dim = size_t(orbit - dims.begin());

  const codec::Rfpack with_maps = codec::Rfpack::open(maps_pack), with_textures = codec::Rfpack::open(textures_pack);
  codec::TextureDecoder maps_decoder(with_maps.info(), [&](size_t i) { return with_maps.image(i); });
  codec::TextureDecoder textures_decoder(with_textures.info(), [&](size_t i) { return with_textures.image(i); });
  gpu::ContextOptions device;
  device.device = gpu::parse_device_preference(common.device);
  device.validation = common.validation;
  gpu::Context context(device);
  codec::ContentRaster raster(context, scene, space, with_maps.info().filter);
  const GoldRenderSettings settings = gold_settings(space, o);
  const float gamma = with_maps.info().gamma;

  // Test views evenly along the orbit's first samples − 1 intervals; other dimensions at 0.
  std::vector<int> views;
  for (int k = 0; k < o.views; ++k)
    views.push_back(int(std::lround(double(k) * (orbit->samples - 2) / std::max(1, o.views - 1))));
  views.erase(std::unique(views.begin(), views.end()), views.end());

  struct Pooled {
    double sse = 0, values = 0;
  };
  std::map<std::string, std::array<Pooled, kMethodCount>> pooled;
  json rows = json::array();
  std::map<std::vector<uint32_t>, std::vector<Image>> probes;  // by the sample's non-view indices
  for (const char* kind : {"on", "halfway", "above"}) {
    for (int v : views) {
      std::vector<double> point(dims.size(), 0.0);
      point[orbit_dim] = v + (std::string(kind) == "halfway" ? 0.5 : 0.0);
      std::vector<int> nearest_index(dims.size(), 0);
      nearest_index[orbit_dim] = v;  // halfway: both neighbours are nearest; the lower one
      const size_t nearest = space.linear_index(nearest_index);
      const std::vector<uint32_t> nearest_sample(nearest_index.begin(), nearest_index.end());
      const auto pose = [&](Scene& s) {
        space.apply_at(s, point);
        if (std::string(kind) == "above")
          raise_camera(s, s.cameras.at(size_t(space.camera_index())), *orbit, o.tilt_deg);
      };

      Scene posed = scene;
      pose(posed);
      // The reference takes several times the compile's samples, so its own noise does not
      // cap the figures (two independent renders at equal samples disagree by their noise).
      GoldRenderSettings view_settings = settings;
      view_settings.samples_per_pixel *= o.reference_spp_factor;
      view_settings.min_samples *= o.reference_spp_factor;
      view_settings.seed = 7919 + nearest * 3 +
                           (std::string(kind) == "halfway" ? 1
                            : std::string(kind) == "above" ? 2
                                                           : 0);
      const GoldLayers gold = render_gold(posed, posed.cameras.at(size_t(space.camera_index())), view_settings);
      const ObjectLayers* object = gold.find(e.object);
      if (!object) throw internal_error("the gold render has no '{}'", e.object);
      std::vector<bool> mask(gold.combined.pixel_count());
      size_t pixels = 0;
      for (size_t p = 0; p < mask.size(); ++p) pixels += mask[p] = object->coverage.pixels()[p].r >= 0.999f;
      if (pixels == 0) {
        log::info("envmap bench: '{}' covers no pixel wholly at view {} {}", e.object, kind, v);
        continue;
      }
      const std::vector<uint8_t> reference = codec::display_bytes(gold.combined, gamma);

      // The methods, as the reflector's only object (the rest occlude through the depth pre-pass).
      std::array<std::optional<codec::ObjectTexture>, kMethodCount> drawn;
      const std::vector<std::optional<codec::ObjectTexture>> maps =
          codec::decode_textures(maps_decoder, with_maps.info(), nearest_sample);
      const std::vector<std::optional<codec::ObjectTexture>> textures =
          codec::decode_textures(textures_decoder, with_textures.info(), nearest_sample);
      drawn[0] = maps[r];
      drawn[2] = textures[r];
      if (drawn[0] && drawn[0]->reflection) {
        const codec::ObjectReflection& layered = *drawn[0]->reflection;
        if (std::optional<std::vector<Image>> single =
                single_layer_map(context, scene, space, o.work, nearest, e, uint32_t(layered.distant.at(0).width()),
                                 o.pyramid_weight.value_or(EnvironmentInferenceSettings{}.pyramid_weight))) {
          drawn[1] = drawn[0];
          drawn[1]->reflection->local.clear();
          drawn[1]->reflection->distant = std::move(*single);
          drawn[1]->reflection->split_hull = false;
        }
        std::vector<uint32_t> key = nearest_sample;
        key[orbit_dim] = 0;
        auto probe = probes.find(key);
        if (probe == probes.end()) {
          Scene at = scene;
          space.apply(at, nearest);
          probe =
              probes.emplace(key, render_probe(at, r, layered.distant_impostor.origin, o.probe_size, settings)).first;
        }
        drawn[3] = drawn[0];
        drawn[3]->reflection->local.clear();
        drawn[3]->reflection->distant = probe->second;
        drawn[3]->reflection->split_hull = false;
        // The layered maps as the envmap stage wrote them, before coding (the impostors are the
        // pack's, which are the files').
        const fs::path dir = o.work / "samples" / std::to_string(nearest) / "envmap";
        drawn[4] = drawn[0];
        drawn[4]->reflection->distant = read_cube_map_exr(dir / (e.object + ".distant.exr")).levels;
        if (!layered.local.empty())
          drawn[4]->reflection->local = read_cube_map_exr(dir / (e.object + ".local.exr")).levels;
      }
      json row = {{"kind", kind}, {"view", point[orbit_dim]}, {"nearest_sample", nearest}, {"pixels", pixels}};
      std::string line = fmt::format("{:8} view {:4.1f}:", kind, point[orbit_dim]);
      for (int m = 0; m < kMethodCount; ++m) {
        if (!drawn[m]) {
          row[kMethods[m]] = nullptr;
          continue;
        }
        std::vector<std::optional<codec::ObjectTexture>> only(scene.objects.size());
        only[r] = drawn[m];
        const std::vector<uint8_t> frame = codec::display_bytes(raster.render_posed(pose, only), gamma);
        Pooled& p = pooled[kind][size_t(m)];
        const double db = masked_psnr(frame, reference, mask, &p.sse, &p.values);
        row[kMethods[m]] = db;
        line += fmt::format(" {} {:.2f}", kMethods[m], db);
      }
      log::info("envmap bench: {}", line);
      rows.push_back(row);
      maps_decoder.clear();
      textures_decoder.clear();
    }
  }

  json result = {{"space", o.space.string()},
                 {"reflector", e.object},
                 {"near", e.near},
                 {"tilt_deg", o.tilt_deg},
                 {"probe_size", o.probe_size},
                 {"pack_ratio", o.ratio},
                 {"samples_per_pixel", settings.samples_per_pixel},
                 {"reference_samples_per_pixel", settings.samples_per_pixel * o.reference_spp_factor},
                 {"device", context.info().name},
                 {"views", rows}};
  std::string table = fmt::format(
      "| viewpoints | layered PEM | single-layer PEM | textures (nearest) | static probe | layered PEM, uncoded |\n"
      "| --- | ---: | ---: | ---: | ---: | ---: |\n");
  for (const char* kind : {"on", "halfway", "above"}) {
    json& summary = result["pooled_psnr_db"][kind];
    std::string cells;
    for (int m = 0; m < kMethodCount; ++m) {
      const Pooled& p = pooled[kind][size_t(m)];
      const double db = p.values > 0 ? pooled_psnr_db(p.sse, p.values, 255.0) : std::nan("");
      summary[kMethods[m]] = p.values > 0 ? json(db) : json(nullptr);
      cells += p.values > 0 ? fmt::format(" {:.2f} |", db) : " – |";
    }
    table += fmt::format("| {} |{}\n", kind, cells);
  }
  result["seconds"] = seconds_since(start);
  const std::string summary = fmt::format(
      "envmap bench: '{}' of {}, PSNR (dB) of its fully covered pixels against fresh gold renders, {} s\n\n", e.object,
      o.space.string(), result["seconds"].get<double>());
  fs::create_directories(fs::absolute(o.out).parent_path());
  write_text_file_atomic(o.out, result.dump(2) + "\n");
  write_text_file_atomic(fs::path(o.out).replace_extension(".md"), summary + table);
  fmt::print("{}{}", summary, table);
  return 0;
}

}  // namespace
}  // namespace rayfold

int main(int argc, char** argv) {
  using namespace rayfold;
  return run_program("rayfold-bench-envmap", [&] {
    CLI::App app{"Environment maps off the sampled path: a reflector's pixels against fresh gold renders.",
                 "rayfold-bench-envmap"};
    cli::CommonOptions common;
    cli::add_common_options(app, common);
    BenchOptions o;
    app.add_option("--space", o.space, "space.json")->required();
    app.add_option("--reflector", o.reflector, "The reflector (default: the space's first)");
    app.add_option("--views", o.views, "Test view indices along the orbit")->capture_default_str();
    app.add_option("--tilt", o.tilt_deg, "Degrees above the orbit of the raised views")->capture_default_str();
    app.add_option("--probe-size", o.probe_size, "Face size of the static probe")->capture_default_str();
    app.add_option("--ratio", o.ratio, "Target ratio of the packs")->capture_default_str();
    app.add_option("--spp", o.spp, "Gold samples per pixel of the compile (default: the space's)");
    app.add_option("--reference-spp-factor", o.reference_spp_factor,
                   "The fresh gold renders' samples per pixel, as a multiple of the compile's")
        ->capture_default_str();
    app.add_option("--pyramid-weight", o.pyramid_weight, "The maps' pyramidal weight (`rayfold-compile all`)");
    app.add_option("--work", o.work, "Work directory (reused between runs)")->capture_default_str();
    app.add_option("--out", o.out, "Result JSON (a .md beside it)")->capture_default_str();
    if (const int code = cli::parse(app, argc, argv); code >= 0) return code;
    cli::apply_log_options(common);
    return bench(o, common);
  });
}
