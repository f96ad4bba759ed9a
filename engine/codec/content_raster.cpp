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

}  // namespace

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
  if (textures.size() != scene_.objects.size())
    throw internal_error("{} object textures for a scene of {} objects", textures.size(), scene_.objects.size());
  auto& [cut_scene, raster_ptr] = geometry_for(textures);
  gpu::ObjectRaster& raster = *raster_ptr;
  Scene posed = cut_scene;
  space_.apply(posed, sample);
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
    const Image drawn = raster.render_textured(posed, clip_from_world, o, chart.mapping.uv_to_texture, texture, sampler,
                                               target_width, target_height);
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
