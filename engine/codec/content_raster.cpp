#include "engine/codec/content_raster.h"

#include <cmath>

#include "engine/core/error.h"
#include "engine/image/color.h"
#include "engine/image/metrics.h"
#include "engine/infer/chart.h"
#include "engine/infer/chart_mip_chain.h"
#include "engine/infer/display_filter.h"
#include "engine/infer/texel_id_capture.h"

namespace rayfold::codec {
Chart to_chart(const BlockChart& c) {
  Chart chart;
  chart.cut_u = c.cut_u;
  chart.cut_v = c.cut_v;
  chart.cut = {c.cut[0], c.cut[1]};
  const auto& m = c.uv_to_texture;  // row-major 2×3
  chart.uv_to_texture = glm::mat3x2(m[0], m[3], m[1], m[4], m[2], m[5]);
  chart.width = c.width;
  chart.height = c.height;
  chart.used_width = c.used_width;
  chart.used_height = c.used_height;
  chart.wraps_u = c.wraps_u;
  chart.wraps_v = c.wraps_v;
  return chart;
}

namespace {

Image to_image(const LevelImage& level) {
  Image image(int(level.width), int(level.height));
  for (uint32_t y = 0; y < level.height; ++y)
    for (uint32_t x = 0; x < level.width; ++x)
      image.at(int(x), int(y)) = glm::vec4(level.at(x, y, 0), level.at(x, y, 1), level.at(x, y, 2), 1.0f);
  return image;
}

}  // namespace

ContentRaster::ContentRaster(gpu::Context& context, const Scene& scene, const ParameterSpace& space, gpu::FilterMode filter)
    : context_(context), scene_(scene), space_(space), filter_(filter) {}

ContentRaster::~ContentRaster() = default;

ContentRaster::CutGeometry& ContentRaster::geometry_for(const std::vector<std::optional<ObjectTexture>>& textures) {
  std::vector<size_t> key;
  for (const auto& t : textures) key.push_back(t ? t->block : SIZE_MAX);
  auto it = captures_.find(key);
  if (it == captures_.end()) {
    Scene cut = scene_;
    for (size_t o = 0; o < textures.size(); ++o)
      if (textures[o]) cut.objects[o].mesh = with_branch_cut(scene_.objects[o].mesh, to_chart(*textures[o]->chart));
    auto capture = std::make_unique<TexelIdCapture>(context_, cut);
    it = captures_.emplace(key, std::make_pair(std::move(cut), std::move(capture))).first;
  }
  return it->second;
}

Image ContentRaster::render(size_t sample, const std::vector<std::optional<ObjectTexture>>& textures) {
  if (textures.size() != scene_.objects.size())
    throw internal_error("{} object textures for a scene of {} objects", textures.size(), scene_.objects.size());
  auto& [cut_scene, capture_ptr] = geometry_for(textures);
  TexelIdCapture& capture = *capture_ptr;
  Scene posed = cut_scene;
  space_.apply(posed, sample);
  const Camera& camera = posed.cameras[size_t(space_.camera_index())];
  const int s = std::max(1, space_.image().supersampling);
  const uint32_t width = uint32_t(space_.image().width), height = uint32_t(space_.image().height);

  Image frame(int(width) * s, int(height) * s, glm::vec4(0.0f));
  for (size_t o = 0; o < textures.size(); ++o) {
    if (!textures[o]) continue;
    const ObjectTexture& t = *textures[o];
    const BlockChart& chart = *t.chart;
    CaptureRequest request;
    request.object = o;
    request.texture_width = chart.width;
    request.texture_height = chart.height;
    request.filter = filter_;
    request.image_width = width * uint32_t(s);
    request.image_height = height * uint32_t(s);
    request.uv_transform = to_chart(chart).uv_to_texture;
    request.address_u = chart.wraps_u ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp;
    request.address_v = chart.wraps_v ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp;

    // The texels in the capture's layout: every level for filters that read several, else one.
    TexelLayout layout = TexelLayout::full_chain(chart.width, chart.height);
    if (filter_ == gpu::FilterMode::Bilinear || filter_ == gpu::FilterMode::Nearest) {
      layout.levels = 1;
      layout.level_offset.resize(1);
    }
    std::vector<Image> levels;
    if (!t.levels.empty()) {
      for (const LevelImage& l : t.levels) levels.push_back(to_image(l));
    } else {
      levels = build_used_region_mips(to_image(t.level0), chart.used_width, chart.used_height);
    }
    if (levels.size() < layout.levels) throw internal_error("object {}: {} MIP levels, {} needed", o, levels.size(), layout.levels);
    std::vector<glm::vec4> texels(layout.texel_count());
    for (uint32_t l = 0; l < layout.levels; ++l)
      for (uint32_t y = 0; y < layout.level_height(l); ++y)
        for (uint32_t x = 0; x < layout.level_width(l); ++x) texels[layout.column(l, x, y)] = levels[l].at(int(x), int(y));

    const Image drawn = capture.render_textured(posed, camera, request, texels);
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
