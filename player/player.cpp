#include "player/player.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "engine/codec/content_raster.h"  // to_impostor
#include "engine/codec/laplacian_pyramid.h"
#include "engine/core/error.h"
#include "engine/core/timing.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/reflector_shading.h"
#include "engine/gpu/scene_geometry.h"
#include "player/environment_builder.h"
#include "player/frame_renderer.h"
#include "player/level_decoder.h"
#include "player/texture_builder.h"

namespace rayfold::player {
namespace {

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// One level image a texture needs, with its level counted from the leaves (for the lifetime).
struct LevelUse {
  uint32_t image;
  uint32_t level_from_leaf;
};

// A reflector's two maps, by their index here.
constexpr codec::Layer kMapLayers[] = {codec::Layer::EnvironmentLocal, codec::Layer::EnvironmentDistant};

// What one object shows this frame: its texture's block, its maps' blocks where its reflections
// are maps, and, per contributing sample, the level images of each layer (top first) and the
// sample's weight.
struct ObjectPlan {
  std::optional<size_t> block;
  std::array<std::optional<size_t>, 2> maps;  // local, distant
  struct Sample {
    std::array<std::vector<LevelUse>, codec::kLayerCount> layers;
    float weight = 1.0f;
  };
  std::vector<Sample> samples;
};

// What a frame draws from: every object's texture and, for reflectors, their maps.
struct FrameTextures {
  std::vector<ObjectTexture> textures;
  std::vector<std::array<CubeTexture, 2>> maps;  // local, distant
  explicit FrameTextures(size_t objects) : textures(objects), maps(objects) {}
};

// Timestamps written around the stages of a frame.
enum Stamp : uint32_t { kStart, kDecoded, kTextured, kDrawn, kStampCount };

}  // namespace

struct Player::Impl {
  Impl(gpu::Context& c, const PlaybackContent& content, const PlayerSettings& s)
      : context(c),
        content(content),
        info(content.pack.info()),
        settings(s),
        cache(s.cache),
        decoder(c, content.pack, s.decode_threads),
        builder(c, info.filter, info.gamma),
        environment_builder(c, info.gamma),
        renderer(c, info.filter, s.supersampling > 0 ? s.supersampling : content.space.image().supersampling,
                 info.gamma),
        command_pool(c.device(), vk::CommandPoolCreateInfo{.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                                           .queueFamilyIndex = c.queue_family()}),
        fence(c.device(), vk::FenceCreateInfo{}),
        timestamps(c.device(),
                   vk::QueryPoolCreateInfo{.queryType = vk::QueryType::eTimestamp, .queryCount = kStampCount}) {
    vk::raii::CommandBuffers buffers(c.device(),
                                     vk::CommandBufferAllocateInfo{.commandPool = *command_pool,
                                                                   .level = vk::CommandBufferLevel::ePrimary,
                                                                   .commandBufferCount = 1});
    command_buffer = std::move(buffers.front());
    pose_scene = content.scene;
    for (Object& o : pose_scene.objects) o.mesh = Mesh{};  // posing needs the nodes only
    for (const Object& o : content.scene.objects) uncut.push_back(single_object_geometry(o, o.mesh));
    blocks_of_object.resize(content.scene.objects.size());
    maps_of_object.resize(content.scene.objects.size());
    for (size_t b = 0; b < info.blocks.size(); ++b) {
      const codec::ObjectBlock& block = info.blocks[b];
      if (!block.is_environment_map()) {
        blocks_of_object.at(block.object).push_back(b);
        continue;
      }
      const bool local = codec::environment_layer(block) == codec::Layer::EnvironmentLocal;
      maps_of_object.at(block.object)[local ? 0 : 1].push_back(b);
    }
    check_device_limits();
    // Every texture block's cut geometry up front: a block crossing then costs decoding only.
    for (size_t b = 0; b < info.blocks.size(); ++b)
      if (!info.blocks[b].is_environment_map()) cut_geometry(b);
    textures = FrameTextures(content.scene.objects.size());
    renderer.resize(s.width ? s.width : info.frame_width, s.height ? s.height : info.frame_height);
  }

  // Textures the device cannot hold are refused up front, naming the object.
  void check_device_limits() const {
    const gpu::DeviceInfo& device = context.info();
    for (const codec::ObjectBlock& b : info.blocks) {
      const uint64_t w = b.chart.width, h = b.chart.height;
      if (w > device.max_image_dimension_2d || h > device.max_image_dimension_2d ||
          w * h * 16 * 4 / 3 > device.max_storage_range)
        throw bad_input("object '{}' has a {}x{} texture, beyond what {} holds ({} per side, {} MiB per buffer)",
                        info.objects.at(b.object), w, h, device.name, device.max_image_dimension_2d,
                        device.max_storage_range >> 20)
            .in_file(content.pack.path().string());
    }
  }

  std::unique_ptr<gpu::SceneGeometry> single_object_geometry(const Object& object, const Mesh& mesh) {
    Scene one;
    one.objects.push_back(object);
    one.objects.back().mesh = mesh;
    return std::make_unique<gpu::SceneGeometry>(context, one);
  }

  // The object's geometry with the branch cut of block b's chart, made once.
  const gpu::SceneGeometry& cut_geometry(size_t b) {
    auto it = cut.find(b);
    if (it == cut.end()) {
      const codec::ObjectBlock& block = info.blocks[b];
      const Object& object = content.scene.objects[block.object];
      it = cut.emplace(b, single_object_geometry(object, gpu::with_branch_cut(object.mesh, block.chart.mapping))).first;
    }
    return *it->second;
  }

  std::optional<size_t> block_of(size_t object, std::span<const uint32_t> sample) const {
    return block_among(blocks_of_object[object], sample);
  }

  std::optional<size_t> block_among(const std::vector<size_t>& blocks, std::span<const uint32_t> sample) const {
    for (size_t b : blocks) {
      const codec::ObjectBlock& block = info.blocks[b];
      bool inside = true;
      for (size_t d = 0; d < sample.size() && inside; ++d)
        inside = sample[d] >= block.first[d] && sample[d] < block.first[d] + block.count[d];
      if (inside) return b;
    }
    return std::nullopt;
  }

  // The level images of a layer's leaf at `sample` in block b, top level first.
  std::vector<LevelUse> levels_of(size_t b, codec::Layer layer, std::span<const uint32_t> sample) const {
    const codec::ObjectBlock& block = info.blocks[b];
    const codec::LayerPyramid& pyramid = block.layers[size_t(layer)];
    std::vector<uint32_t> leaf(sample.size());
    for (size_t d = 0; d < sample.size(); ++d) leaf[d] = sample[d] - block.first[d];
    std::vector<LevelUse> uses;
    for (size_t k = 0; k < pyramid.levels.size(); ++k)
      uses.push_back({pyramid.levels[k].first_image + codec::level_cell(block.count, pyramid.levels[k].shift, leaf),
                      uint32_t(pyramid.levels.size() - 1 - k)});
    return uses;
  }

  // Per object: the block shown and the samples that make its texture. With --blend, the
  // samples around the point that fall in the nearest sample's block, their weights
  // renormalized (a texture is only defined within one chart).
  std::vector<ObjectPlan> plan(const ParameterPoint& point) const {
    const std::vector<uint32_t> nearest = nearest_sample(point, info.samples);
    std::vector<WeightedSample> around =
        settings.blend ? blend_samples(point, info.samples) : std::vector<WeightedSample>{{nearest, 1.0}};
    std::vector<ObjectPlan> plans(content.scene.objects.size());
    for (size_t o = 0; o < plans.size(); ++o) {
      ObjectPlan& p = plans[o];
      p.block = block_of(o, nearest);
      if (!p.block) continue;
      for (size_t m = 0; m < 2; ++m) p.maps[m] = block_among(maps_of_object[o][m], nearest);
      double total = 0;
      for (const WeightedSample& s : around) {
        if (block_of(o, s.index) != p.block) continue;
        ObjectPlan::Sample sample;
        for (int layer = 0; layer < codec::kTextureLayerCount; ++layer)
          sample.layers[size_t(layer)] = levels_of(*p.block, codec::Layer(layer), s.index);
        // A map's blocks are its texture's, so the samples around are in them too.
        for (size_t m = 0; m < 2; ++m)
          if (p.maps[m]) sample.layers[size_t(kMapLayers[m])] = levels_of(*p.maps[m], kMapLayers[m], s.index);
        sample.weight = float(s.weight);
        total += s.weight;
        p.samples.push_back(std::move(sample));
      }
      for (auto& s : p.samples) s.weight = float(s.weight / total);
    }
    return plans;
  }

  static std::vector<uint32_t> images_of(const std::vector<ObjectPlan>& plans) {
    std::set<uint32_t> images;
    for (const ObjectPlan& p : plans)
      for (const auto& s : p.samples)
        for (const auto& layer : s.layers)
          for (const LevelUse& u : layer) images.insert(u.image);
    return {images.begin(), images.end()};
  }

  // Looks up every level image of the plans in the cache; decodes the missing ones into it
  // (recording their GPU half into `cmd`). Returns the images decoded.
  std::vector<uint32_t> fetch_levels(const vk::raii::CommandBuffer& cmd, const std::vector<ObjectPlan>& plans,
                                     FrameStats& stats) {
    std::map<uint32_t, uint32_t> level_of;
    for (const ObjectPlan& p : plans)
      for (const auto& s : p.samples)
        for (const auto& layer : s.layers)
          for (const LevelUse& u : layer) level_of[u.image] = u.level_from_leaf;
    std::vector<uint32_t> missing;
    for (const auto& [image, level] : level_of) {
      if (cache.find(image)) ++stats.images_reused;
      else missing.push_back(image);
    }
    decoder.cancel_except(missing);
    stats.entropy_decode_ms = decoder.finish_entropy(missing);
    std::vector<gpu::Buffer> decoded = decoder.record_decode(cmd, missing);
    for (size_t i = 0; i < missing.size(); ++i)
      cache.insert(missing[i], level_of.at(missing[i]), std::move(decoded[i]));
    stats.images_decoded = uint32_t(missing.size());
    return missing;
  }

  const gpu::Buffer* held(const LevelUse& u) const {
    const gpu::Buffer* b = cache.held(u.image);
    if (!b) throw internal_error("level image {} left the cache within its frame", u.image);
    return b;
  }

  // Records every object's texture, and every reflector's maps, from the cached level images into `out`.
  void build_textures(const vk::raii::CommandBuffer& cmd, const std::vector<ObjectPlan>& plans, FrameTextures& out) {
    for (size_t o = 0; o < plans.size(); ++o) {
      const ObjectPlan& p = plans[o];
      if (!p.block) continue;
      std::vector<TextureSource> sources;
      for (const auto& s : p.samples) {
        TextureSource source;
        source.weight = s.weight;
        for (int layer = 0; layer < codec::kTextureLayerCount; ++layer)
          for (const LevelUse& u : s.layers[size_t(layer)]) source.layers[size_t(layer)].push_back(held(u));
        sources.push_back(std::move(source));
      }
      builder.record(cmd, info.blocks[*p.block].chart, sources, out.textures[o]);
      for (size_t m = 0; m < 2; ++m) {
        if (!p.maps[m]) continue;
        std::vector<MapSource> maps;
        for (const auto& s : p.samples) {
          MapSource source;
          source.weight = s.weight;
          for (const LevelUse& u : s.layers[size_t(kMapLayers[m])]) source.levels.push_back(held(u));
          maps.push_back(std::move(source));
        }
        environment_builder.record(cmd, info.blocks[*p.maps[m]], maps, out.maps[o][m]);
      }
    }
  }

  // A reflector's uniforms for this frame, written into its buffer (the frame before is done).
  ReflectorDraw reflector_draw(size_t o, const ObjectPlan& p, const std::array<CubeTexture, 2>& maps,
                               std::span<const uint32_t> nearest) {
    const codec::ObjectBlock& distant = info.blocks[*p.maps[1]];
    gpu::ReflectorPlacement placement;
    placement.world_from_object = pose_scene.object_to_world(pose_scene.objects[o]);
    const Camera& camera = pose_scene.cameras.at(size_t(content.space.camera_index()));
    placement.eye = glm::vec3(glm::inverse(pose_scene.view_matrix(camera))[3]);
    placement.distant = codec::to_impostor(distant.environment.impostor(codec::leaf_in_block(distant, nearest)));
    if (p.maps[0]) {
      const codec::ObjectBlock& local = info.blocks[*p.maps[0]];
      placement.local = codec::to_impostor(local.environment.impostor(codec::leaf_in_block(local, nearest)));
    }
    placement.split_hull = distant.environment.split_hull;
    const Object& object = content.scene.objects[o];
    const Material& material = content.scene.material_of(object);
    placement.schlick = reflection_schlick(material, glm::vec3(material.base_color));
    const gpu::ReflectorUniforms uniforms = gpu::reflector_uniforms(placement);
    auto [buffer, made] = reflector_uniforms.try_emplace(o);
    if (made)
      buffer->second =
          gpu::Buffer(context, sizeof(uniforms), vk::BufferUsageFlagBits::eUniformBuffer, gpu::MemoryUse::Upload);
    buffer->second.upload(context, std::span<const gpu::ReflectorUniforms>(&uniforms, 1));
    auto [hull, new_hull] = hull_flags.try_emplace(o);
    if (new_hull)
      hull->second = gpu::hull_flags(context, convex_hull_triangles(object.mesh.positions, object.mesh.indices));
    return {&buffer->second, p.maps[0] ? &maps[0].image : nullptr, &maps[1].image, &hull->second};
  }

  std::vector<DrawItem> draw_items(const ParameterPoint& point, const std::vector<ObjectPlan>& plans,
                                   const FrameTextures& made) {
    const std::vector<uint32_t> nearest = nearest_sample(point, info.samples);
    std::vector<DrawItem> items;
    for (size_t o = 0; o < plans.size(); ++o) {
      DrawItem item;
      item.object_to_world = pose_scene.object_to_world(pose_scene.objects[o]);
      if (plans[o].block) {
        item.geometry = &cut_geometry(*plans[o].block);
        item.chart = &info.blocks[*plans[o].block].chart;
        item.texture = &made.textures[o].image;
        if (plans[o].maps[1]) item.reflector = reflector_draw(o, plans[o], made.maps[o], nearest);
      } else {
        item.geometry = uncut[o].get();
      }
      items.push_back(item);
    }
    return items;
  }

  void pose(const ParameterPoint& point) {
    if (settings.blend) {
      content.space.apply_at(pose_scene, point);
    } else {
      const std::vector<uint32_t> n = nearest_sample(point, info.samples);
      content.space.apply(pose_scene, content.space.linear_index(std::vector<int>(n.begin(), n.end())));
    }
  }

  glm::mat4 clip_from_world() const {
    const Camera& camera = pose_scene.cameras.at(size_t(content.space.camera_index()));
    return pose_scene.projection_matrix(camera, float(renderer.width()) / float(renderer.height())) *
           pose_scene.view_matrix(camera);
  }

  size_t sample_key(const ParameterPoint& point) const {
    const std::vector<uint32_t> n = nearest_sample(point, info.samples);
    return content.space.linear_index(std::vector<int>(n.begin(), n.end()));
  }

  FrameStats render(const ParameterPoint& point, const ParameterPoint* next) {
    const auto start = Clock::now();
    if (point.size() != info.samples.size())
      throw usage_error("a point of {} parameters for content of {} dimensions", point.size(), info.samples.size());
    FrameStats stats;
    stats.sample = sample_key(point);
    cache.begin_frame(++frame);
    const std::vector<ObjectPlan> plans = plan(point);
    pose(point);

    const auto predecoded_it = predecoded.find(stats.sample);
    const bool use_predecoded = predecoded_it != predecoded.end() && !settings.blend;
    const vk::raii::CommandBuffer& cmd = command_buffer;
    cmd.reset();
    cmd.begin(vk::CommandBufferBeginInfo{.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    cmd.resetQueryPool(*timestamps, 0, kStampCount);
    cmd.writeTimestamp(vk::PipelineStageFlagBits::eTopOfPipe, *timestamps, kStart);
    if (!use_predecoded) fetch_levels(cmd, plans, stats);
    gpu::barrier_all(cmd);
    cmd.writeTimestamp(vk::PipelineStageFlagBits::eBottomOfPipe, *timestamps, kDecoded);
    if (!use_predecoded) build_textures(cmd, plans, textures);
    gpu::barrier_all(cmd);
    cmd.writeTimestamp(vk::PipelineStageFlagBits::eBottomOfPipe, *timestamps, kTextured);
    renderer.record(cmd, clip_from_world(),
                    draw_items(point, plans, use_predecoded ? predecoded_it->second : textures));
    cmd.writeTimestamp(vk::PipelineStageFlagBits::eBottomOfPipe, *timestamps, kDrawn);
    cmd.end();
    const vk::CommandBuffer handle = *cmd;
    context.queue().submit(vk::SubmitInfo{.commandBufferCount = 1, .pCommandBuffers = &handle}, *fence);

    // While the device works, start the CPU half of what the next frame will miss.
    if (next && !use_predecoded && !predecoded.count(sample_key(*next)))
      for (uint32_t image : images_of(plan(*next)))
        if (!cache.contains(image)) decoder.prefetch(image);

    if (context.device().waitForFences(*fence, true, UINT64_MAX) != vk::Result::eSuccess)
      throw internal_error("frame fence");
    context.device().resetFences(*fence);
    const auto [result, ticks] =
        timestamps.getResults<uint64_t>(0, kStampCount, kStampCount * sizeof(uint64_t), sizeof(uint64_t),
                                        vk::QueryResultFlagBits::e64 | vk::QueryResultFlagBits::eWait);
    const double tick_ms = double(context.info().timestamp_period_ns) * 1e-6;
    stats.gpu_decode_ms = double(ticks[kDecoded] - ticks[kStart]) * tick_ms;
    stats.additions_ms = double(ticks[kTextured] - ticks[kDecoded]) * tick_ms;
    stats.draw_ms = double(ticks[kDrawn] - ticks[kTextured]) * tick_ms;
    stats.total_ms = ms_since(start);
    return stats;
  }

  void predecode(const std::vector<ParameterPoint>& points) {
    for (const ParameterPoint& point : points) {
      const size_t key = sample_key(point);
      if (predecoded.count(key)) continue;
      FrameTextures made(content.scene.objects.size());
      const std::vector<ObjectPlan> plans = plan(nearest_point(point));
      cache.begin_frame(++frame);
      FrameStats ignored;
      std::vector<uint32_t> decoded;
      context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
        fetch_levels(cmd, plans, ignored);
        gpu::barrier_all(cmd);
        build_textures(cmd, plans, made);
      });
      predecoded.emplace(key, std::move(made));
    }
  }

  ParameterPoint nearest_point(const ParameterPoint& point) const {
    const std::vector<uint32_t> n = nearest_sample(point, info.samples);
    return ParameterPoint(n.begin(), n.end());
  }

  gpu::Context& context;
  const PlaybackContent& content;
  const codec::ContentInfo& info;
  PlayerSettings settings;
  LevelCache cache;
  LevelDecoder decoder;
  TextureBuilder builder;
  EnvironmentBuilder environment_builder;
  FrameRenderer renderer;
  vk::raii::CommandPool command_pool;
  vk::raii::CommandBuffer command_buffer = nullptr;
  vk::raii::Fence fence;
  vk::raii::QueryPool timestamps;
  Scene pose_scene;
  std::vector<std::unique_ptr<gpu::SceneGeometry>> uncut;
  std::map<size_t, std::unique_ptr<gpu::SceneGeometry>> cut;
  std::vector<std::vector<size_t>> blocks_of_object;               // texture blocks
  std::vector<std::array<std::vector<size_t>, 2>> maps_of_object;  // local, distant map blocks
  FrameTextures textures{0};
  std::map<size_t, FrameTextures> predecoded;
  std::map<size_t, gpu::Buffer> reflector_uniforms, hull_flags;  // per reflector
  uint64_t frame = 0;
};

Player::Player(gpu::Context& context, const PlaybackContent& content, const PlayerSettings& settings)
    : impl_(std::make_unique<Impl>(context, content, settings)) {}

Player::~Player() = default;

FrameStats Player::render(const ParameterPoint& point, const ParameterPoint* next) {
  return impl_->render(point, next);
}
void Player::predecode(const std::vector<ParameterPoint>& points) { impl_->predecode(points); }
void Player::resize(uint32_t width, uint32_t height) {
  impl_->renderer.resize(std::max(width, 1u), std::max(height, 1u));
}
uint32_t Player::width() const { return impl_->renderer.width(); }
uint32_t Player::height() const { return impl_->renderer.height(); }
gpu::GpuImage& Player::display_image() { return impl_->renderer.display(); }
const LevelCache& Player::cache() const { return impl_->cache; }

std::vector<uint8_t> Player::read_rgb8() {
  const std::vector<std::byte> rgba = impl_->renderer.display().download_level(impl_->context, 0, 0);
  std::vector<uint8_t> rgb(rgba.size() / 4 * 3);
  for (size_t p = 0; p < rgba.size() / 4; ++p)
    for (int c = 0; c < 3; ++c) rgb[p * 3 + size_t(c)] = uint8_t(rgba[p * 4 + size_t(c)]);
  return rgb;
}

Image Player::read_linear() {
  Image image{int(width()), int(height())};
  const std::vector<float> floats = impl_->renderer.linear().download<float>(impl_->context, image.pixel_count() * 4);
  std::memcpy(image.floats().data(), floats.data(), floats.size() * sizeof(float));
  return image;
}

}  // namespace rayfold::player
