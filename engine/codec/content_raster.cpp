#include "engine/codec/content_raster.h"

#include <cmath>

#include "engine/core/error.h"
#include "engine/gpu/chart_mip_chain.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/sampler.h"
#include "engine/image/color.h"
#include "engine/image/metrics.h"
#include "engine/image/pixel_filter.h"

namespace rayfold::codec {
namespace {

Image to_image(const LevelImage& level) {
  Image image(int(level.width), int(level.height));
  for (uint32_t y = 0; y < level.height; ++y)
    for (uint32_t x = 0; x < level.width; ++x)
      image.at(int(x), int(y)) = glm::vec4(level.at(x, y, 0), level.at(x, y, 1), level.at(x, y, 2), 1.0f);
  return image;
}

std::vector<glm::vec4> cube_texels(const std::vector<Image>& levels) {
  std::vector<glm::vec4> texels;
  for (const Image& level : levels) texels.insert(texels.end(), level.pixels().begin(), level.pixels().end());
  return texels;
}

}  // namespace

Impostor to_impostor(const MapImpostor& stored) {
  Impostor i;
  i.shape = ImpostorShape(stored.shape);
  i.center = stored.center;
  i.half_extent = stored.half_extent;
  i.origin = stored.origin;
  return i;
}

std::vector<std::optional<ObjectTexture>> decode_textures(TextureDecoder& decoder, const ContentInfo& info,
                                                          std::span<const uint32_t> sample) {
  std::vector<std::optional<ObjectTexture>> textures(info.objects.size());
  for (uint32_t o = 0; o < info.objects.size(); ++o) {
    const std::optional<size_t> block = decoder.block_of(o, sample);
    if (!block) continue;
    ObjectTexture t{&info.blocks[*block].chart, *block, {}, {}, decode_reflection(decoder, info, o, sample)};
    t.level0 = decoder.decode_linear(*block, Layer::Diffuse, sample);
    const LevelImage specular = decoder.decode_linear(*block, Layer::Specular, sample);
    for (size_t v = 0; v < t.level0.rgb.size(); ++v) t.level0.rgb[v] += specular.rgb[v];
    textures[o] = std::move(t);
  }
  return textures;
}

std::optional<ObjectReflection> decode_reflection(TextureDecoder& decoder, const ContentInfo& info, uint32_t object,
                                                  std::span<const uint32_t> sample) {
  const std::optional<size_t> distant = decoder.environment_block_of(object, Layer::EnvironmentDistant, sample);
  if (!distant) return std::nullopt;
  ObjectReflection r;
  const ObjectBlock& d = info.blocks[*distant];
  r.distant = decoder.decode_environment(*distant, sample);
  r.distant_impostor = to_impostor(d.environment.impostor(leaf_in_block(d, sample)));
  r.split_hull = d.environment.split_hull;
  if (const std::optional<size_t> local = decoder.environment_block_of(object, Layer::EnvironmentLocal, sample)) {
    const ObjectBlock& l = info.blocks[*local];
    r.local = decoder.decode_environment(*local, sample);
    r.local_impostor = to_impostor(l.environment.impostor(leaf_in_block(l, sample)));
  }
  return r;
}

MapImpostor to_map_impostor(const Impostor& i) { return {uint8_t(i.shape), i.center, i.half_extent, i.origin}; }

ContentRaster::ContentRaster(gpu::Context& context, const Scene& scene, const ParameterSpace& space,
                             gpu::FilterMode filter)
    : context_(context), scene_(scene), space_(space), filter_(filter) {}

ContentRaster::~ContentRaster() = default;

ContentRaster::CutGeometry& ContentRaster::geometry_for(const std::vector<std::optional<ObjectTexture>>& textures) {
  std::vector<size_t> key;
  for (const auto& t : textures) key.push_back(t ? t->block : SIZE_MAX);
  auto it = rasters_.find(key);
  if (it == rasters_.end()) {
    Scene cut = scene_;
    for (size_t o = 0; o < textures.size(); ++o)
      if (textures[o]) cut.objects[o].mesh = gpu::with_branch_cut(scene_.objects[o].mesh, textures[o]->chart->mapping);
    auto raster = std::make_unique<gpu::ObjectRaster>(context_, cut);
    it = rasters_.emplace(key, std::make_pair(std::move(cut), std::move(raster))).first;
  }
  return it->second;
}

Image ContentRaster::render(size_t sample, const std::vector<std::optional<ObjectTexture>>& textures) {
  return render_posed([&](Scene& scene) { space_.apply(scene, sample); }, textures);
}

Image ContentRaster::render_posed(const std::function<void(Scene&)>& pose,
                                  const std::vector<std::optional<ObjectTexture>>& textures) {
  if (textures.size() != scene_.objects.size())
    throw internal_error("{} object textures for a scene of {} objects", textures.size(), scene_.objects.size());
  auto& [cut_scene, raster_ptr] = geometry_for(textures);
  gpu::ObjectRaster& raster = *raster_ptr;
  Scene posed = cut_scene;
  pose(posed);
  const Camera& camera = posed.cameras[size_t(space_.camera_index())];
  const int s = std::max(1, space_.image().supersampling);
  const uint32_t width = uint32_t(space_.image().width), height = uint32_t(space_.image().height);
  const uint32_t target_width = width * uint32_t(s), target_height = height * uint32_t(s);
  const glm::mat4 clip_from_world =
      posed.projection_matrix(camera, float(target_width) / float(target_height)) * posed.view_matrix(camera);

  Image frame(int(target_width), int(target_height), glm::vec4(0.0f));
  for (size_t o = 0; o < textures.size(); ++o) {
    if (!textures[o]) continue;
    const ObjectTexture& t = *textures[o];
    const BlockChart& chart = *t.chart;

    // Every level for filters that read several, else level 0 only (as capture lays them out).
    const uint32_t needed = filter_ == gpu::FilterMode::Bilinear || filter_ == gpu::FilterMode::Nearest
                                ? 1u
                                : gpu::full_mip_count(chart.width, chart.height);
    std::vector<Image> levels;
    if (!t.levels.empty()) {
      for (const LevelImage& l : t.levels) levels.push_back(to_image(l));
    } else {
      levels = gpu::build_used_region_mips(to_image(t.level0), chart.used_width, chart.used_height);
    }
    if (levels.size() < needed) throw internal_error("object {}: {} MIP levels, {} needed", o, levels.size(), needed);
    std::vector<glm::vec4> texels;
    for (uint32_t l = 0; l < needed; ++l)
      for (uint32_t y = 0; y < gpu::mip_size(chart.height, l); ++y)
        for (uint32_t x = 0; x < gpu::mip_size(chart.width, l); ++x) texels.push_back(levels[l].at(int(x), int(y)));

    const gpu::GpuImage texture = gpu::upload_texture(context_, chart.width, chart.height, needed, texels);
    const vk::raii::Sampler sampler =
        gpu::make_sampler(context_, filter_, chart.mapping.wraps_u ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp,
                          chart.mapping.wraps_v ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp);
    const Image drawn = t.reflection ? render_reflector(raster, posed, clip_from_world, o, t, texture, sampler,
                                                        target_width, target_height)
                                     : raster.render_textured(posed, clip_from_world, o, chart.mapping.uv_to_texture,
                                                              texture, sampler, target_width, target_height);
    // Depth-tested against the whole scene, objects never overlap: the frame is their sum.
    for (size_t p = 0; p < frame.pixel_count(); ++p) {
      const glm::vec4 v = drawn.pixels()[p];
      if (v.a > 0.0f) frame.pixels()[p] += glm::vec4(glm::vec3(v), 0.0f);
    }
  }
  for (glm::vec4& p : frame.pixels()) p.a = 1.0f;
  const std::vector<bool> everywhere(frame.pixel_count(), true);
  return filter_image_to_display(frame, everywhere, PixelFilter(), s);
}

Image ContentRaster::render_reflector(gpu::ObjectRaster& raster, const Scene& posed, const glm::mat4& clip_from_world,
                                      size_t o, const ObjectTexture& t, const gpu::GpuImage& texture,
                                      const vk::raii::Sampler& sampler, uint32_t width, uint32_t height) {
  const ObjectReflection& r = *t.reflection;
  if (!schlick_) schlick_ = std::make_unique<gpu::GpuImage>(gpu::schlick_table(context_));
  auto hull = hull_flags_.find(o);
  if (hull == hull_flags_.end()) {
    const Mesh& mesh = scene_.objects[o].mesh;
    hull = hull_flags_.emplace(o, gpu::hull_flags(context_, convex_hull_triangles(mesh.positions, mesh.indices))).first;
  }
  const auto upload = [&](const std::vector<Image>& levels) {
    return gpu::upload_cube_map(context_, uint32_t(levels.at(0).width()), uint32_t(levels.size()), cube_texels(levels));
  };
  const gpu::GpuImage distant = upload(r.distant);
  const std::optional<gpu::GpuImage> local = r.local.empty() ? std::nullopt : std::optional(upload(r.local));
  const Object& object = posed.objects[o];
  const Camera& camera = posed.cameras[size_t(space_.camera_index())];
  gpu::ReflectorPlacement placement;
  placement.world_from_object = posed.object_to_world(object);
  placement.eye = glm::vec3(glm::inverse(posed.view_matrix(camera))[3]);
  if (local) placement.local = r.local_impostor;
  placement.distant = r.distant_impostor;
  placement.split_hull = r.split_hull;
  const Material& material = posed.material_of(object);
  placement.schlick = reflection_schlick(material, glm::vec3(material.base_color));
  const gpu::ReflectorUniforms uniforms = gpu::reflector_uniforms(placement);
  gpu::Buffer buffer(context_, sizeof(uniforms), vk::BufferUsageFlagBits::eUniformBuffer, gpu::MemoryUse::Upload);
  buffer.upload(context_, std::span<const gpu::ReflectorUniforms>(&uniforms, 1));
  const vk::raii::Sampler cube_sampler = gpu::make_sampler(context_, gpu::FilterMode::Trilinear);
  const vk::raii::Sampler table_sampler = gpu::make_sampler(context_, gpu::FilterMode::Bilinear);
  return raster.render_reflector(posed, clip_from_world, o, t.chart->mapping.uv_to_texture,
                                 {.diffuse = &texture,
                                  .diffuse_sampler = *sampler,
                                  .uniforms = &buffer,
                                  .local = local ? &*local : &distant,
                                  .distant = &distant,
                                  .cube_sampler = *cube_sampler,
                                  .schlick = schlick_.get(),
                                  .schlick_sampler = *table_sampler,
                                  .hull = &hull->second},
                                 width, height);
}

std::vector<uint8_t> display_bytes(const Image& linear, float gamma) {
  std::vector<uint8_t> out(linear.pixel_count() * 3);
  for (size_t p = 0; p < linear.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c) {
      const float v = gamma_encode(std::clamp(linear.pixels()[p][c], 0.0f, 1.0f), gamma);
      out[p * 3 + size_t(c)] = static_cast<uint8_t>(std::lround(255.0f * v));
    }
  return out;
}

double psnr_8bit(std::span<const uint8_t> a, std::span<const uint8_t> b) {
  if (a.size() != b.size() || a.empty()) throw internal_error("PSNR of frames of {} and {} bytes", a.size(), b.size());
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = double(a[i]) - double(b[i]);
    sum += d * d;
  }
  const double mse = sum / double(a.size());
  return psnr_db(mse, 255.0);
}

}  // namespace rayfold::codec
