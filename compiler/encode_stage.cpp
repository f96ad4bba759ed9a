// `rayfold-compile encode`: the inferred textures of the whole parameter space compressed into one
// .rfpack (docs/design.md, "Texture compression"): per object and block of its staggered grid a Laplacian pyramid
// per lighting layer, one storage allocation for all level images under the target size, the
// container around them. Then the written file is read back and every sample rasterized from
// its decoded textures, so the report's PSNR is that of what a player would show.
//
// With --decimate N the textures are coded at 1/2^N of their inferred resolution per axis (the
// thesis's decimated textures, 4.8.1.2: faster decoding, lower quality): each leaf is level N of
// its used-region MIP chain and its block's chart shrinks to match; uv_to_texture maps to
// normalized texture coordinates, so it stays.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/envmap_files.h"
#include "compiler/gold_frame.h"
#include "compiler/report.h"
#include "compiler/stages.h"
#include "compiler/work_dir.h"
#include "engine/codec/content_raster.h"
#include "engine/codec/cube_atlas.h"
#include "engine/codec/rfpack.h"
#include "engine/codec/texture_decoder.h"
#include "engine/codec/texture_encoder.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/core/progress.h"
#include "engine/core/timing.h"
#include "engine/gpu/chart_mip_chain.h"
#include "engine/image/cube_map.h"
#include "engine/image/exr_mipmap.h"
#include "engine/image/metrics.h"
#include "engine/scene/glb_packing.h"
#include "engine/scene/parameter_space.h"

namespace rayfold::compiler {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using codec::Layer;

fs::path texture_path(const fs::path& work, size_t sample, const std::string& object, Layer layer) {
  return sample_paths(work, sample).dir / "textures" / fmt::format("{}.{}.exr", object, codec::to_string(layer));
}

codec::LevelImage level_of(const Image& image) {
  codec::LevelImage out(uint32_t(image.width()), uint32_t(image.height()));
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x)
      for (int c = 0; c < 3; ++c) out.at(uint32_t(x), uint32_t(y), c) = image.at(x, y)[c];
  return out;
}

codec::BlockChart chart_from_json(const json& j, const fs::path& file) {
  try {
    codec::BlockChart c;
    c.width = j.at("width").get<uint32_t>();
    c.height = j.at("height").get<uint32_t>();
    c.used_width = j.at("used_width").get<uint32_t>();
    c.used_height = j.at("used_height").get<uint32_t>();
    // Row-major 2×3 in the file; glm's matrix is indexed [column][row].
    for (int i = 0; i < 6; ++i) c.mapping.uv_to_texture[i % 3][i / 3] = j.at("uv_to_texture").at(i).get<float>();
    c.mapping.cut_u = j.at("cut_u").get<bool>();
    c.mapping.cut_v = j.at("cut_v").get<bool>();
    c.mapping.cut = {j.at("cut").at(0).get<float>(), j.at("cut").at(1).get<float>()};
    c.mapping.wraps_u = j.at("wraps_u").get<bool>();
    c.mapping.wraps_v = j.at("wraps_v").get<bool>();
    return c;
  } catch (const json::exception& e) {
    throw bad_input("malformed chart: {}", e.what()).in_file(file.string());
  }
}

// The chart of a texture decimated `levels` times: its MIP level `levels` (never below 1×1).
codec::BlockChart decimated(codec::BlockChart chart, uint32_t levels) {
  chart.width = std::max(1u, chart.width >> std::min(levels, 31u));
  chart.height = std::max(1u, chart.height >> std::min(levels, 31u));
  chart.used_width = gpu::used_mip_size(chart.used_width, levels);
  chart.used_height = gpu::used_mip_size(chart.used_height, levels);
  return chart;
}

class EncodeStage {
 public:
  explicit EncodeStage(const GlobalOptions& global, const EncodeOptions& options)
      : global_(global),
        options_(options),
        space_(ParameterSpace::load(options.space_file)),
        scene_(space_.load_scene()) {
    if (options.ratio && options.bytes) throw usage_error("give --ratio or --bytes, not both");
    if (!options.ratio && !options.bytes) throw usage_error("give a target size: --ratio R or --bytes N");
    const ImageSettings& image = space_.image();
    // A .gltf goes into the pack as the equivalent .glb, so the player needs no side-car files.
    scene_glb_ = scene_as_glb(space_.scene_path());
    raw_bytes_ = uint64_t(image.width) * uint64_t(image.height) * 3 * space_.sample_count();
    target_bytes_ = options.bytes ? *options.bytes : uint64_t(std::llround(double(raw_bytes_) / *options.ratio));
  }

  int run() {
    const auto start = Clock::now();
    gather_blocks();
    codec::EncodeSettings settings;
    settings.codec = options_.codec;
    settings.alpha = options_.alpha;
    settings.adaptive = options_.adaptive;
    settings.threads = options_.threads;
    settings.gamma = gamma_;
    log::info("encode: {} blocks of {} objects, {} level-0 textures per layer; measuring rate-distortion curves",
              sources_.size(), scene_.objects.size(), space_.sample_count());
    codec::TextureEncoder encoder(
        sources_, areas_, [&](size_t b, Layer l) { return load_leaves(b, l); }, settings);

    // Everything but the scene and the space counts against the target: the images, and the
    // metadata and container around them. The (compressed) metadata's size depends on which
    // images are kept, so the image budget is corrected by what the first tries miss by.
    codec::ContentPack pack = make_pack(encoder.structure());
    const uint64_t fixed = counted_bytes(pack);
    if (fixed >= target_bytes_)
      throw bad_input("a target of {} bytes is smaller than the content's metadata alone ({} bytes): raise it",
                      target_bytes_, fixed);
    int64_t budget = int64_t(target_bytes_ - fixed);
    std::optional<std::pair<codec::EncodedTextures, codec::ContentPack>> best;
    uint64_t best_bytes = 0;
    // Four corrections by the miss; should none of them fit (the metadata's size can jump with
    // the images kept, so the corrections may straddle the target), back off by twice the
    // overshoot, then four times, ... until one does: the budget 0 always fits.
    int overshoots = 0;
    for (int attempt = 0; budget >= 0 && (attempt < 4 || (!best && attempt < 24)); ++attempt) {
      codec::EncodedTextures tried = encoder.code(size_t(budget));
      codec::ContentPack tried_pack = make_pack(tried);
      const uint64_t bytes = counted_bytes(tried_pack);
      log::debug("encode: image budget {} gives {} bytes for a target of {}", budget, bytes, target_bytes_);
      if (bytes <= target_bytes_ && (!best || bytes > best_bytes)) {
        best_bytes = bytes;
        best.emplace(std::move(tried), std::move(tried_pack));
      }
      if (bytes <= target_bytes_ && double(bytes) >= 0.995 * double(target_bytes_)) break;
      const int64_t miss = int64_t(target_bytes_) - int64_t(bytes);
      if (attempt < 3 || miss >= 0) {
        budget += miss;
      } else {
        budget = budget == 0 ? -1 : std::max<int64_t>(0, budget + (miss << std::min(++overshoots, 20)));
      }
    }
    if (!best) throw internal_error("no image budget kept the content under {} bytes", target_bytes_);
    codec::EncodedTextures coded = std::move(best->first);
    pack = std::move(best->second);
    codec::write_rfpack(options_.out, pack);
    const double encode_seconds = seconds_since(start);

    const codec::Rfpack written = codec::Rfpack::open(options_.out);
    const codec::PackSizes sizes = codec::pack_sizes(written);
    const uint64_t counted = sizes.file - sizes.scene - sizes.space;
    log::info("encode: {} bytes ({} of textures and metadata, {:.1f}:1 against {} raw frame bytes), scene {} bytes",
              sizes.file, counted, double(raw_bytes_) / double(counted), raw_bytes_, sizes.scene);

    json section = {{"target_ratio", double(raw_bytes_) / double(target_bytes_)},
                    {"target_bytes", target_bytes_},
                    {"achieved_ratio", double(raw_bytes_) / double(counted)},
                    {"bytes", counted},
                    {"file_bytes", sizes.file},
                    {"file_ratio", double(raw_bytes_) / double(sizes.file)},
                    {"scene_bytes", sizes.scene},
                    {"raw_bytes", raw_bytes_},
                    {"codec", codec::to_string(options_.codec)},
                    {"adaptive", options_.adaptive},
                    {"combined_layers", options_.combine_layers},
                    {"decimate", options_.decimate},
                    {"alpha", options_.alpha},
                    {"gamma", pack.info.gamma},
                    {"blocks", sources_.size()},
                    {"images", pack.info.images.size()},
                    {"images_dropped", dropped(coded)},
                    {"allocation",
                     {{"lambda", coded.allocation.lambda},
                      {"mean_object_mse", coded.allocation.mean_group_mse},
                      {"capped_objects", capped_names(coded)},
                      {"cap_met", coded.allocation.cap_met}}},
                    {"seconds",
                     {{"measure", coded.measure_seconds},
                      {"allocate", coded.allocate_seconds},
                      {"code", coded.code_seconds},
                      {"total", encode_seconds}}},
                    {"bytes_per", bytes_per(written, sizes)},
                    {"environment_maps", mapped_names()},
                    {"notes", notes_}};
    if (options_.evaluate) evaluate(written, section);
    update_report(options_.work_dir, "encode", section);
    return 0;
  }

 private:
  // The reflectors whose reflections are coded as their environment maps: those the envmap
  // stage ran for (at every sample, then), unless --no-envmaps.
  void gather_reflectors() {
    mapped_.assign(scene_.objects.size(), false);
    if (!options_.envmaps) return;
    size_t with_stats = 0;
    for (size_t s = 0; s < space_.sample_count(); ++s)
      with_stats += fs::exists(environment_stats_path(options_.work_dir, s));
    const std::vector<EnvironmentMapObject>& reflectors = space_.environment_maps();
    if (reflectors.empty()) return;
    if (with_stats == 0) {
      for (const EnvironmentMapObject& e : reflectors)
        notes_.push_back(fmt::format(
            "'{}': no environment maps in the work directory (run `rayfold-compile envmap`): its reflections are "
            "coded as its specular texture",
            e.object));
      return;
    }
    for (size_t s = 0; s < space_.sample_count(); ++s)
      if (!fs::exists(environment_stats_path(options_.work_dir, s)))
        throw bad_input("sample {} has no environment maps ({}): run `rayfold-compile envmap` over every sample first",
                        s, environment_stats_path(options_.work_dir, s).string());
    for (const EnvironmentMapObject& e : reflectors) mapped_[size_t(e.index)] = true;
  }

  // A reflector's environment map (`layer`) over one of its texture's blocks: none when no sample
  // of the block has that map.
  std::optional<codec::BlockSource> environment_source(const codec::BlockSource& texture,
                                                       const std::vector<size_t>& samples, Layer layer) const {
    const std::string& name = scene_.objects[texture.object].name;
    const char* file_layer = codec::to_string(layer);
    codec::BlockSource source;
    source.object = texture.object;
    source.first = texture.first;
    source.count = texture.count;
    source.layers = {layer};
    std::vector<std::optional<Impostor>> impostors(samples.size());
    for (uint32_t leaf = 0; leaf < samples.size(); ++leaf) {
      const fs::path file = environment_map_path(options_.work_dir, samples[leaf], name, file_layer);
      if (!fs::exists(file)) {
        source.unseen.push_back(leaf);
        continue;
      }
      const CubeMapExr map = read_cube_map_exr(file);
      if (source.environment.face_size == 0) source.environment.face_size = map.size();
      if (map.size() != source.environment.face_size)
        throw bad_input("a {} map of faces {} wide among maps {} wide: run `rayfold-compile envmap` again", file_layer,
                        map.size(), source.environment.face_size)
            .in_file(file.string());
      const auto attribute = map.attributes.find("impostor");
      if (attribute == map.attributes.end()) throw bad_input("map has no impostor attribute").in_file(file.string());
      impostors[leaf] = impostor_from_json(attribute->second, file);
    }
    if (source.unseen.size() == samples.size()) return std::nullopt;
    // One impostor where they agree (a reflector that does not move), else one per leaf; an
    // unseen leaf takes the first seen one's.
    const Impostor first = *impostors[first_seen(source)];
    std::vector<codec::MapImpostor> stored;
    for (const auto& i : impostors) stored.push_back(codec::to_map_impostor(i ? *i : first));
    const bool one = std::all_of(stored.begin(), stored.end(), [&](const auto& i) { return i == stored.front(); });
    source.environment.impostors = one ? std::vector<codec::MapImpostor>{stored.front()} : stored;
    // With no near objects the stage split the hull: pixels of hull triangles fit the distant map.
    for (const EnvironmentMapObject& e : space_.environment_maps())
      if (size_t(e.index) == texture.object) source.environment.split_hull = e.near.empty();
    const uint32_t s = source.environment.face_size;
    const uint32_t w = codec::cube_atlas_width(s, layer == Layer::EnvironmentLocal), h = codec::cube_atlas_height(s);
    source.chart = {w, h, w, h, {}};
    // A map's error reaches the pixel through the Fresnel factor F, in the display's gamma
    // domain as F^(1/γ) times its error in the map's: weighted by F̄^(2/γ), F̄ the mean over a
    // surface seen in projection, f0 + (f90 − f0)·E[(1 − cos θ)⁵] with E = 1/21.
    const Material& material = scene_.material_of(scene_.objects[texture.object]);
    const SchlickTerms f = reflection_schlick(material, glm::vec3(material.base_color));
    const glm::vec3 mean = f.f0 + (f.f90 - f.f0) / 21.0f;
    source.weight = std::pow(0.2126 * mean.r + 0.7152 * mean.g + 0.0722 * mean.b, 2.0 / gamma_);  // Rec. 709
    return source;
  }

  // Every block of every object's staggered grid, as infer left it in the work directory.
  void gather_blocks() {
    gather_reflectors();
    std::map<std::string, uint32_t> index;
    for (size_t o = 0; o < scene_.objects.size(); ++o) index[scene_.objects[o].name] = uint32_t(o);
    std::vector<double> covered(scene_.objects.size(), 0.0);
    const size_t grids = std::min<size_t>(size_t(space_.block_grids()), scene_.objects.size());
    for (int stagger = 0; stagger < int(grids); ++stagger)
      for (size_t b = 0; b < space_.block_count(stagger); ++b) {
        const fs::path file = block_dir(options_.work_dir, stagger, b) / "charts.json";
        if (!fs::exists(file))
          throw bad_input("block {} of grid {} has no charts ({}): run `rayfold-compile infer` over every sample first",
                          b, stagger, file.string());
        json charts;
        try {
          charts = json::parse(read_text_file(file));
        } catch (const json::exception& e) {
          throw bad_input("malformed charts: {}", e.what()).in_file(file.string());
        }
        if (charts.value("version", 0) != 2)
          throw bad_input("charts version {} is not 2: run `rayfold-compile infer` again", charts.value("version", 0))
              .in_file(file.string());
        const ParameterSpace::BlockRange range = space_.block_range(b, stagger);
        for (const json& c : charts.at("charts")) {
          const std::string name = c.value("object", "");
          if (!index.count(name)) throw bad_input("chart of unknown object '{}'", name).in_file(file.string());
          codec::BlockSource source;
          source.object = index[name];
          source.first.assign(range.first.begin(), range.first.end());
          source.count.assign(range.count.begin(), range.count.end());
          const std::vector<size_t> samples = space_.block_samples(b, stagger);
          // Fail before any work when a texture is missing; infer marks the samples at which
          // an object its block sees covers no pixel enough.
          for (uint32_t leaf = 0; leaf < samples.size(); ++leaf)
            if (unseen_at(samples[leaf], name)) source.unseen.push_back(leaf);
          covered[source.object] += c.value("covered_pixels", 0.0);
          if (source.unseen.size() == samples.size()) continue;  // drawn nowhere in the block
          inferred_charts_.push_back(chart_from_json(c, file));
          source.chart = decimated(inferred_charts_.back(), options_.decimate);
          std::vector<codec::BlockSource> maps;
          if (mapped_[source.object])
            for (Layer l : {Layer::EnvironmentDistant, Layer::EnvironmentLocal})
              if (std::optional<codec::BlockSource> map = environment_source(source, samples, l)) maps.push_back(*map);
          // A block of the reflector's whose samples have no distant map keeps its reflections
          // in the specular texture.
          if (!maps.empty() && maps.front().layers.front() == Layer::EnvironmentDistant) {
            source.layers = {Layer::Diffuse};
          } else {
            maps.clear();
          }
          block_samples_.push_back(samples);
          sources_.push_back(std::move(source));
          for (codec::BlockSource& map : maps) {
            inferred_charts_.push_back(map.chart);
            block_samples_.push_back(samples);
            sources_.push_back(std::move(map));
          }
        }
      }
    // The sampler the textures were inferred for, which the player must use: one for all.
    for (size_t i = 0; i < sources_.size(); ++i) {
      if (is_map(sources_[i])) continue;
      const fs::path t = texture_path(options_.work_dir, block_samples_[i][first_seen(sources_[i])],
                                      scene_.objects[sources_[i].object].name, Layer::Diffuse);
      const std::string mode = read_mipmap_exr(t).attributes["filter"];
      const gpu::FilterMode filter = gpu::parse_filter_mode(mode);
      if (i > 0 && filter != filter_)
        throw bad_input(
            "textures were inferred for {} and {} filtering: run `rayfold-compile infer` again with one --filter",
            gpu::to_string(filter_), mode);
      filter_ = filter;
    }
    areas_.resize(scene_.objects.size());
    for (size_t o = 0; o < areas_.size(); ++o) areas_[o] = covered[o] / double(space_.sample_count());
  }

  // Whether infer found `object` covering no pixel enough at `sample`; throws when the sample
  // has neither its textures nor that mark (infer has not run there).
  bool unseen_at(size_t sample, const std::string& object) const {
    const fs::path marker = sample_paths(options_.work_dir, sample).dir / "textures" / fmt::format("{}.unseen", object);
    for (Layer l : {Layer::Diffuse, Layer::Specular}) {
      const fs::path t = texture_path(options_.work_dir, sample, object, l);
      if (fs::exists(t)) continue;
      if (fs::exists(marker)) return true;
      throw bad_input("sample {} has no inferred texture {}: run `rayfold-compile infer` over every sample first",
                      sample, t.string());
    }
    return false;
  }

  static size_t first_seen(const codec::BlockSource& source) {
    size_t leaf = 0;
    while (leaf < source.unseen.size() && source.unseen[leaf] == leaf) ++leaf;
    return leaf;
  }

  static bool is_map(const codec::BlockSource& source) { return source.environment.face_size != 0; }

  static bool leaf_unseen(const codec::BlockSource& source, size_t leaf) {
    return std::binary_search(source.unseen.begin(), source.unseen.end(), uint32_t(leaf));
  }

  std::vector<codec::LevelImage> load_leaves(size_t block, Layer layer) const {
    if (codec::is_environment(layer)) return read_map_leaves(block, layer);
    // A reflector coded with its maps has no specular layer to combine.
    if (!options_.combine_layers || sources_[block].layers.size() == 1) return read_leaves(block, layer);
    // One layer holding the sum (the comparison of thesis figure 4.13): the specular pyramid
    // is all zeros and costs nothing.
    std::vector<codec::LevelImage> sum = read_leaves(block, Layer::Diffuse);
    if (layer == Layer::Specular) {
      for (codec::LevelImage& leaf : sum) std::fill(leaf.rgb.begin(), leaf.rgb.end(), 0.0f);
      return sum;
    }
    const std::vector<codec::LevelImage> specular = read_leaves(block, Layer::Specular);
    for (size_t i = 0; i < sum.size(); ++i)
      for (size_t v = 0; v < sum[i].rgb.size(); ++v) sum[i].rgb[v] += specular[i].rgb[v];
    return sum;
  }

  std::vector<codec::LevelImage> read_leaves(size_t block, Layer layer) const {
    std::vector<codec::LevelImage> leaves;
    const std::string& name = scene_.objects[sources_[block].object].name;
    for (size_t leaf = 0; leaf < block_samples_[block].size(); ++leaf) {
      if (leaf_unseen(sources_[block], leaf)) {  // the encoder fills it in
        leaves.emplace_back(0, 0);
        continue;
      }
      const size_t s = block_samples_[block][leaf];
      const fs::path file = texture_path(options_.work_dir, s, name, layer);
      MipmapExr texture = read_mipmap_exr(file);
      const codec::BlockChart& chart = inferred_charts_[block];
      if (texture.levels.empty() || uint32_t(texture.levels[0].width()) != chart.width ||
          uint32_t(texture.levels[0].height()) != chart.height)
        throw bad_input("texture is not the {}x{} of its chart: run `rayfold-compile infer` again", chart.width,
                        chart.height)
            .in_file(file.string());
      for (const glm::vec4& p : texture.levels[0].pixels())
        if (!std::isfinite(p.r) || !std::isfinite(p.g) || !std::isfinite(p.b))
          throw bad_input("texture has non-finite texels").in_file(file.string());
      if (options_.decimate == 0) {
        leaves.push_back(level_of(texture.levels[0]));
        continue;
      }
      const std::vector<Image> chain =
          gpu::build_used_region_mips(texture.levels[0], chart.used_width, chart.used_height);
      const Image& level = chain[std::min<size_t>(options_.decimate, chain.size() - 1)];
      const codec::BlockChart& coded = sources_[block].chart;
      if (uint32_t(level.width()) != coded.width || uint32_t(level.height()) != coded.height)
        throw internal_error("decimated texture is {}x{}, its chart {}x{}", level.width(), level.height(), coded.width,
                             coded.height)
            .in_file(file.string());
      leaves.push_back(level_of(level));
    }
    return leaves;
  }

  // A map's leaves as cube atlases, coded already (cube_atlas.h).
  std::vector<codec::LevelImage> read_map_leaves(size_t block, Layer layer) const {
    std::vector<codec::LevelImage> leaves;
    const codec::BlockSource& source = sources_[block];
    for (size_t leaf = 0; leaf < block_samples_[block].size(); ++leaf) {
      if (leaf_unseen(source, leaf)) {
        leaves.emplace_back(0, 0);
        continue;
      }
      const fs::path file = environment_map_path(options_.work_dir, block_samples_[block][leaf],
                                                 scene_.objects[source.object].name, codec::to_string(layer));
      const CubeMapExr map = read_cube_map_exr(file);
      if (map.size() != source.environment.face_size)
        throw bad_input("map changed since encode began: run `rayfold-compile envmap` and encode again")
            .in_file(file.string());
      for (const Image& level : map.levels)
        for (const glm::vec4& p : level.pixels())
          if (!std::isfinite(p.r) || !std::isfinite(p.g) || !std::isfinite(p.b) || !std::isfinite(p.a))
            throw bad_input("map has non-finite texels").in_file(file.string());
      leaves.push_back(codec::cube_atlas(map.levels, layer == Layer::EnvironmentLocal, gamma_));
    }
    return leaves;
  }

  // A reflector's maps at a sample as the work directory holds them (uncompressed).
  std::optional<codec::ObjectReflection> inferred_reflection(size_t sample, uint32_t object) const {
    const std::string& name = scene_.objects[object].name;
    const fs::path distant = environment_map_path(options_.work_dir, sample, name, "distant");
    if (!fs::exists(distant)) return std::nullopt;
    codec::ObjectReflection r;
    CubeMapExr map = read_cube_map_exr(distant);
    r.distant = std::move(map.levels);
    r.distant_impostor = impostor_from_json(map.attributes["impostor"], distant);
    const fs::path local = environment_map_path(options_.work_dir, sample, name, "local");
    if (fs::exists(local)) {
      map = read_cube_map_exr(local);
      r.local = std::move(map.levels);
      r.local_impostor = impostor_from_json(map.attributes["impostor"], local);
    }
    for (const EnvironmentMapObject& e : space_.environment_maps())
      if (size_t(e.index) == object) r.split_hull = e.near.empty();
    return r;
  }

  codec::ContentPack make_pack(const codec::EncodedTextures& coded) const {
    codec::ContentPack pack;
    codec::ContentInfo& info = pack.info;
    info.frame_width = uint32_t(space_.image().width);
    info.frame_height = uint32_t(space_.image().height);
    for (const Dimension& d : space_.dimensions()) info.samples.push_back(uint32_t(d.samples));
    info.filter = filter_;
    info.gamma = gamma_;
    for (const auto& o : scene_.objects) info.objects.push_back(o.name);
    info.blocks = coded.blocks;
    info.images = coded.images;
    pack.images = coded.streams;
    pack.space_json = read_text_file(options_.space_file);
    pack.scene_glb.assign(reinterpret_cast<const uint8_t*>(scene_glb_.data()),
                          reinterpret_cast<const uint8_t*>(scene_glb_.data()) + scene_glb_.size());
    return pack;
  }

  // What the target counts of a pack: all but the scene and the space's text.
  static uint64_t counted_bytes(const codec::ContentPack& pack) {
    return codec::rfpack_size(pack) - pack.scene_glb.size() - pack.space_json.size();
  }

  static size_t dropped(const codec::EncodedTextures& coded) {
    size_t n = 0;
    for (const auto& s : coded.streams) n += s.empty();
    return n;
  }

  std::vector<std::string> mapped_names() const {
    std::vector<std::string> names;
    for (const codec::BlockSource& source : sources_)
      if (is_map(source) && std::find(names.begin(), names.end(), scene_.objects[source.object].name) == names.end())
        names.push_back(scene_.objects[source.object].name);
    return names;
  }

  std::vector<std::string> capped_names(const codec::EncodedTextures& coded) const {
    std::vector<std::string> names;
    for (uint32_t g : coded.allocation.capped_groups) names.push_back(scene_.objects[g].name);
    return names;
  }

  json bytes_per(const codec::Rfpack& pack, const codec::PackSizes& sizes) const {
    json objects = json::object();
    const codec::ContentInfo& info = pack.info();
    for (size_t i = 0; i < info.images.size(); ++i) {
      const codec::ImageEntry& e = info.images[i];
      json& layer = objects[info.objects[info.blocks[e.block].object]][codec::to_string(e.layer)];
      if (!layer.contains("levels")) layer["levels"] = json::array();
      while (layer["levels"].size() <= e.level) layer["levels"].push_back(0);
      layer["levels"][e.level] = layer["levels"][e.level].get<uint64_t>() + pack.image_bytes(i);
      layer["bytes"] = layer.value("bytes", uint64_t{0}) + pack.image_bytes(i);
    }
    return {{"objects", objects},
            {"layers",
             {{"diffuse", sizes.per_layer[0]},
              {"specular", sizes.per_layer[1]},
              {"local", sizes.per_layer[2]},
              {"distant", sizes.per_layer[3]}}},
            {"levels", sizes.per_level},
            {"metadata", sizes.info + sizes.overhead}};
  }

  // Frames rasterized from the decoded content against the gold frames, as 8-bit display frames;
  // and, for reference, the same raster of the uncompressed inferred textures.
  void evaluate(const codec::Rfpack& pack, json& section) {
    const std::vector<size_t> samples =
        options_.eval_samples.empty()
            ? parse_sample_list(fmt::format("0-{}", space_.sample_count() - 1), space_.sample_count())
            : parse_sample_list(options_.eval_samples, space_.sample_count());
    gpu::Context context(global_.device);
    const codec::ContentInfo& info = pack.info();
    codec::ContentRaster raster(context, scene_, space_, info.filter);
    codec::TextureDecoder decoder(info, [&](size_t i) { return pack.image(i); });
    double sse[3] = {0, 0, 0};
    double values = 0;
    json frames = json::array();
    ProgressBar progress("evaluate", samples.size(), "frames");
    for (size_t s : samples) {
      const std::vector<int> index = space_.multi_index(s);
      const std::vector<uint32_t> sample(index.begin(), index.end());
      const std::vector<std::optional<codec::ObjectTexture>> decoded = codec::decode_textures(decoder, info, sample);
      std::vector<std::optional<codec::ObjectTexture>> inferred(scene_.objects.size()), rebuilt(scene_.objects.size());
      for (uint32_t o = 0; o < scene_.objects.size(); ++o) {
        const std::optional<size_t> block = decoder.block_of(o, sample);
        if (!block) continue;
        if (codec::is_unseen(info.blocks[*block], sample)) continue;  // nothing inferred there
        // The references are the textures as inferred, in their own (undecimated) chart.
        // A reflector played through its maps shows its diffuse texture and the maps as inferred.
        codec::ObjectTexture full{&inferred_charts_[*block], *block, {}, {}, {}};
        if (decoded[o]->reflection) full.reflection = inferred_reflection(s, o);
        const MipmapExr d = read_mipmap_exr(texture_path(options_.work_dir, s, scene_.objects[o].name, Layer::Diffuse));
        const MipmapExr sp =
            read_mipmap_exr(texture_path(options_.work_dir, s, scene_.objects[o].name, Layer::Specular));
        for (size_t l = 0; l < d.levels.size(); ++l) {
          codec::LevelImage level = level_of(d.levels[l]);
          const codec::LevelImage add = level_of(sp.levels.at(l));
          if (!decoded[o]->reflection)
            for (size_t v = 0; v < level.rgb.size(); ++v) level.rgb[v] += add.rgb[v];
          full.levels.push_back(std::move(level));
        }
        // Level 0 as inferred with the MIP levels rebuilt as the decoder does: what coding only
        // level 0 costs, apart from compression.
        rebuilt[o] = codec::ObjectTexture{&inferred_charts_[*block], *block, full.levels.front(), {}, full.reflection};
        inferred[o] = std::move(full);
      }
      decoder.clear();
      const std::vector<uint8_t> reference = gold_display_frame(options_.work_dir, s, info.gamma);
      const std::vector<uint8_t> played = codec::display_bytes(raster.render(s, decoded), info.gamma);
      const std::vector<uint8_t> ceiling = codec::display_bytes(raster.render(s, inferred), info.gamma);
      const std::vector<uint8_t> level0 = codec::display_bytes(raster.render(s, rebuilt), info.gamma);
      const double db = codec::psnr_8bit(played, reference);
      const double inferred_db = codec::psnr_8bit(ceiling, reference);
      for (int k = 0; k < 3; ++k) {
        const auto& frame = k == 0 ? played : k == 1 ? ceiling : level0;
        for (size_t i = 0; i < frame.size(); ++i)
          sse[k] += (double(frame[i]) - reference[i]) * (double(frame[i]) - reference[i]);
      }
      values += double(reference.size());
      frames.push_back({{"sample", s}, {"psnr_db", db}, {"inferred_psnr_db", inferred_db}});
      progress.advance();
    }
    progress.finish();
    const auto pooled = [&](double e) { return pooled_psnr_db(e, values, 255.0); };
    section["psnr_db"] = pooled(sse[0]);
    section["inferred_psnr_db"] = pooled(sse[1]);
    section["inferred_rebuilt_mips_psnr_db"] = pooled(sse[2]);
    section["evaluated_samples"] = samples.size();
    section["frames"] = frames;
    log::info(
        "encode: PSNR of the played frames vs. gold {:.2f} dB over {} frames (uncompressed inferred textures {:.2f} "
        "dB, "
        "with MIP levels rebuilt from level 0 {:.2f} dB)",
        pooled(sse[0]), samples.size(), pooled(sse[1]), pooled(sse[2]));
  }

  const GlobalOptions& global_;
  const EncodeOptions& options_;
  ParameterSpace space_;
  Scene scene_;
  std::vector<std::byte> scene_glb_;
  gpu::FilterMode filter_ = gpu::FilterMode::Anisotropic;
  uint64_t raw_bytes_ = 0, target_bytes_ = 0;
  std::vector<codec::BlockSource> sources_;         // charts decimated as coded
  std::vector<codec::BlockChart> inferred_charts_;  // per source, the chart as inferred
  std::vector<std::vector<size_t>> block_samples_;  // per source, its samples in block order
  std::vector<double> areas_;
  const float gamma_ = 2.2f;        // the coded domain, x^(1/γ) (thesis 4.6)
  std::vector<bool> mapped_;        // per object: reflections coded as environment maps
  std::vector<std::string> notes_;  // for the report
};

}  // namespace

int run_encode(const GlobalOptions& global, const EncodeOptions& options) { return EncodeStage(global, options).run(); }

}  // namespace rayfold::compiler
