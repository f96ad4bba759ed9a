// Offscreen raster conformance on lavapipe: what the sampler returns for a textured quad is
// checked against bilinear and trilinear filtering computed here in double precision.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "engine/gpu/buffer.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/render_target.h"
#include "engine/gpu/sampler.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

struct Vertex {
  float clip[4];
  float uv[2];
};

// A random texture whose levels are independent of each other, so a wrong level or a wrong
// level weight shows up as a large error rather than hiding behind smooth MIP filtering.
std::vector<Image> random_mip_chain(uint32_t size, uint32_t levels, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  std::vector<Image> chain;
  for (uint32_t l = 0; l < levels; ++l) {
    const int s = static_cast<int>(gpu::mip_size(size, l));
    Image image(s, s);
    for (auto& p : image.pixels()) p = {uniform(rng), uniform(rng), uniform(rng), uniform(rng)};
    chain.push_back(std::move(image));
  }
  return chain;
}

// Bilinear filtering with clamp-to-edge at normalized coordinates (u, v).
glm::dvec4 bilinear(const Image& level, double u, double v) {
  const double s = u * level.width() - 0.5, t = v * level.height() - 0.5;
  const double fs = std::floor(s), ft = std::floor(t);
  const double a = s - fs, b = t - ft;
  auto texel = [&](double x, double y) {
    const int xi = std::clamp(static_cast<int>(x), 0, level.width() - 1);
    const int yi = std::clamp(static_cast<int>(y), 0, level.height() - 1);
    return glm::dvec4(level.at(xi, yi));
  };
  return (1 - a) * (1 - b) * texel(fs, ft) + a * (1 - b) * texel(fs + 1, ft) + (1 - a) * b * texel(fs, ft + 1) +
         a * b * texel(fs + 1, ft + 1);
}

class RasterTest : public test::VulkanTest {
 protected:
  static constexpr uint32_t kSize = 64;

  void release_resources() override {
    texture_.reset();
    target_.reset();
  }

  void make_texture(const std::vector<Image>& chain) {
    const auto size = static_cast<uint32_t>(chain[0].width());
    texture_.emplace(context(), gpu::ImageDesc{.format = vk::Format::eR32G32B32A32Sfloat,
                                               .width = size,
                                               .height = size,
                                               .mip_levels = static_cast<uint32_t>(chain.size())});
    for (uint32_t l = 0; l < chain.size(); ++l) texture_->upload_level(context(), l, 0, chain[l]);
  }

  // Draws two triangles with the given vertices through textured_quad.{vert,frag}.
  Image draw(const std::vector<Vertex>& quad, gpu::FilterMode mode, const std::string& fragment = "textured_quad.frag",
             vk::Format format = vk::Format::eR32G32B32A32Sfloat) {
    target_.emplace(context(), kSize, kSize, std::vector<vk::Format>{format}, true);
    const std::vector<Vertex> vertices = {quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]};
    gpu::Buffer vertex_buffer(context(), vertices.size() * sizeof(Vertex), vk::BufferUsageFlagBits::eVertexBuffer,
                              gpu::MemoryUse::Upload);
    vertex_buffer.upload(context(), std::span<const Vertex>(vertices));
    const gpu::GraphicsPipeline pipeline(
        context(),
        gpu::GraphicsPipelineDesc{
            .vertex_shader = "textured_quad.vert",
            .fragment_shader = fragment,
            .color_formats = {format},
            .depth_format = vk::Format::eD32Sfloat,
            .vertex_stride = sizeof(Vertex),
            .attributes = {{.location = 0, .binding = 0, .format = vk::Format::eR32G32B32A32Sfloat, .offset = 0},
                           {.location = 1, .binding = 0, .format = vk::Format::eR32G32Sfloat, .offset = 16}},
            .bindings = {vk::DescriptorType::eCombinedImageSampler}});
    const vk::raii::Sampler sampler = gpu::make_sampler(context(), mode);
    context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      target_->begin(cmd);
      pipeline.bind(cmd, gpu::DescriptorWrites().sampled_image(0, *texture_, *sampler), kSize, kSize);
      cmd.bindVertexBuffers(0, vertex_buffer.handle(), vk::DeviceSize{0});
      cmd.draw(static_cast<uint32_t>(vertices.size()), 1, 0, 0);
      target_->end(cmd);
    });
    return format == vk::Format::eR32G32B32A32Sfloat ? target_->read_rgba(context(), 0) : Image();
  }

  // A screen-filling quad mapping uv [u0,u1]×[v0,v1] affinely onto the target.
  static std::vector<Vertex> screen_quad(float u0, float v0, float u1, float v1, float depth = 0.5f) {
    return {{{-1, -1, depth, 1}, {u0, v0}},
            {{1, -1, depth, 1}, {u1, v0}},
            {{1, 1, depth, 1}, {u1, v1}},
            {{-1, 1, depth, 1}, {u0, v1}}};
  }

  std::optional<gpu::GpuImage> texture_;
  std::optional<gpu::RenderTarget> target_;
};

double max_abs_error(const Image& rendered, const std::function<glm::dvec4(double, double)>& expected) {
  double worst = 0;
  for (int y = 0; y < rendered.height(); ++y)
    for (int x = 0; x < rendered.width(); ++x) {
      const glm::dvec4 e = expected((x + 0.5) / rendered.width(), (y + 0.5) / rendered.height());
      const glm::dvec4 d = glm::abs(glm::dvec4(rendered.at(x, y)) - e);
      worst = std::max({worst, d.x, d.y, d.z, d.w});
    }
  return worst;
}

TEST_F(RasterTest, BilinearMatchesAnalyticFilteringToFloatRounding) {
  const auto chain = random_mip_chain(16, 1, 7);
  make_texture(chain);
  const float u0 = 0.03f, v0 = 0.11f, u1 = 0.91f, v1 = 0.77f;
  const Image rendered = draw(screen_quad(u0, v0, u1, v1), gpu::FilterMode::Bilinear);
  const double error = max_abs_error(rendered, [&](double sx, double sy) {
    return bilinear(chain[0], u0 + (u1 - u0) * sx, v0 + (v1 - v0) * sy);
  });
  RecordProperty("max_abs_error", std::to_string(error));
  // Texels lie in [0,1]; lavapipe's weights are float, so only interpolation rounding remains.
  EXPECT_LT(error, 2e-6);
}

TEST_F(RasterTest, TrilinearMatchesAnalyticFilteringAtTheDevicesLod) {
  constexpr uint32_t size = 256;
  const auto chain = random_mip_chain(size, gpu::full_mip_count(size, size), 11);
  make_texture(chain);
  // 2.4 texels of level 0 per pixel: LOD log2(2.4) = 1.263, between levels 1 and 2.
  const double footprint = 2.4;
  const float u0 = 0.125f, v0 = 0.25f;
  const auto span = static_cast<float>(footprint * kSize / size);
  const auto quad = screen_quad(u0, v0, u0 + span, v0 + span);
  const Image lods = draw(quad, gpu::FilterMode::Trilinear, "lod_query.frag");
  const Image rendered = draw(quad, gpu::FilterMode::Trilinear);

  // llvmpipe derives the LOD with a fast log2 approximation, so the level weight is the
  // device's, not log2's: the filter is then exact at the LOD the device reports.
  const double lod = lods.at(0, 0).y;
  RecordProperty("device_lod", std::to_string(lod));
  EXPECT_NEAR(lod, std::log2(footprint), 0.05);
  const int level = static_cast<int>(std::floor(lod));
  double lod_spread = 0;
  for (const auto& p : lods.pixels()) lod_spread = std::max(lod_spread, std::abs(p.y - lod));
  // An affine quad has one LOD up to the rounding of the screen-space derivatives.
  EXPECT_LT(lod_spread, 1e-5);

  const double error = max_abs_error(rendered, [&](double sx, double sy) {
    const double u = u0 + span * sx, v = v0 + span * sy;
    const double f = lods.at(static_cast<int>(sx * kSize), static_cast<int>(sy * kSize)).y - level;
    return (1 - f) * bilinear(chain[level], u, v) + f * bilinear(chain[level + 1], u, v);
  });
  RecordProperty("max_abs_error", std::to_string(error));
  // Measured 4.3e-6: the LOD the filter used and the one textureQueryLod reports differ in
  // their last bits (the same ~5e-6 jitter as across pixels), scaled by level differences ≤ 1.
  EXPECT_LT(error, 1e-5);
}

TEST_F(RasterTest, BilinearUnderPerspectiveMatchesPerspectiveCorrectInterpolation) {
  const auto chain = random_mip_chain(32, 1, 3);
  make_texture(chain);
  // A square receding from w = 1 (bottom edge, v = 1) to w = 3 (top edge, v = 0).
  const std::vector<Vertex> quad = {{{-1, 1, 0.5f, 1}, {0, 1}},
                                    {{1, 1, 0.5f, 1}, {1, 1}},
                                    {{1, -3, 1.5f, 3}, {1, 0}},
                                    {{-1, -3, 1.5f, 3}, {0, 0}}};
  const Image rendered = draw(quad, gpu::FilterMode::Bilinear);
  // Invert the projective map: screen Y = (4v-3)/(3-2v), X = (2u-1)/w with w = 3-2v.
  double error = 0;
  int covered = 0;
  for (uint32_t py = 0; py < kSize; ++py)
    for (uint32_t px = 0; px < kSize; ++px) {
      const double X = (px + 0.5) / kSize * 2 - 1, Y = (py + 0.5) / kSize * 2 - 1;
      const double v = 3 * (1 + Y) / (4 + 2 * Y);
      const double u = (X * (3 - 2 * v) + 1) / 2;
      if (u < 0.02 || u > 0.98) continue;  // keep clear of the silhouette
      ++covered;
      const glm::dvec4 d = glm::abs(glm::dvec4(rendered.at(px, py)) - bilinear(chain[0], u, v));
      error = std::max({error, d.x, d.y, d.z, d.w});
    }
  RecordProperty("max_abs_error", std::to_string(error));
  EXPECT_GT(covered, 1500);
  // Perspective division adds a few float roundings to the texture coordinate (×32 texels).
  EXPECT_LT(error, 2e-5);
}

TEST_F(RasterTest, AnisotropicFilterIsAConvexCombinationOfTexels) {
  ASSERT_TRUE(context().info().anisotropy);
  constexpr uint32_t size = 64;
  // Red and green are ramps of u and v at every level, so the texels under a footprint span a
  // narrow range of them; blue and alpha stay independent random values per level.
  auto chain = random_mip_chain(size, gpu::full_mip_count(size, size), 5);
  for (Image& level : chain)
    for (int y = 0; y < level.height(); ++y)
      for (int x = 0; x < level.width(); ++x) {
        level.at(x, y).x = (float(x) + 0.5f) / float(level.width());
        level.at(x, y).y = (float(y) + 0.5f) / float(level.height());
      }
  make_texture(chain);
  // A floor at a grazing angle, receding to w = 8: strongly anisotropic footprints.
  const std::vector<Vertex> quad = {{{-1, 1, 0.5f, 1}, {0, 1}},
                                    {{1, 1, 0.5f, 1}, {1, 1}},
                                    {{1, -8, 4.0f, 8}, {1, 0}},
                                    {{-1, -8, 4.0f, 8}, {0, 0}}};
  const Image aniso = draw(quad, gpu::FilterMode::Anisotropic);
  const Image tri = draw(quad, gpu::FilterMode::Trilinear);
  // The projective map inverted: clip (x, y, w) = (2u − 1, 9v − 8, 8 − 7v), so screen
  // Y = (9v − 8)/(8 − 7v) gives v = 8(1 + Y)/(9 + 7Y), and u = (X·(8 − 7v) + 1)/2.
  auto uv_at = [](double px, double py) {
    const double X = px / kSize * 2 - 1, Y = py / kSize * 2 - 1;
    const double v = 8 * (1 + Y) / (9 + 7 * Y);
    return glm::dvec2((X * (8 - 7 * v) + 1) / 2, v);
  };
  double difference = 0, width_sum = 0, worst_excess = 0;
  int covered = 0;
  for (uint32_t py = 0; py < kSize; ++py)
    for (uint32_t px = 0; px < kSize; ++px) {
      const glm::vec4 p = aniso.at(int(px), int(py));
      for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(p[c]));
      const glm::dvec2 centre = uv_at(px + 0.5, py + 0.5);
      if (centre.x < 0.02 || centre.x > 0.98 || centre.y < 0.02 || centre.y > 0.98)
        continue;  // clear of the silhouette
      ++covered;
      difference = std::max<double>(difference, std::abs(p.x - tri.at(int(px), int(py)).x));
      // The footprint: the box of the uv at the centres of the 3×3 pixels around this one, since
      // derivatives come from 2×2 quads, which reach one pixel either side.
      glm::dvec2 lo(1e9), hi(-1e9);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const glm::dvec2 q = uv_at(px + 0.5 + dx, py + 0.5 + dy);
          lo = glm::min(lo, q);
          hi = glm::max(hi, q);
        }
      // Any level up to one past the trilinear one (the longer axis' texels per pixel), and at
      // each the texels a bilinear tap anywhere in the box can reach.
      const double longest = std::max(hi.x - lo.x, hi.y - lo.y) * size / 2;
      const int last = std::min(int(chain.size()) - 1, int(std::ceil(std::log2(std::max(longest, 1.0)))) + 1);
      glm::dvec4 low(1e9), high(-1e9);
      for (int l = 0; l <= last; ++l) {
        const Image& level = chain[size_t(l)];
        const int n = level.width();
        auto first = [n](double t) { return std::clamp(int(std::floor(t * n - 0.5)), 0, n - 1); };
        auto past = [n](double t) { return std::clamp(int(std::floor(t * n - 0.5)) + 1, 0, n - 1); };
        for (int y = first(lo.y); y <= past(hi.y); ++y)
          for (int x = first(lo.x); x <= past(hi.x); ++x) {
            low = glm::min(low, glm::dvec4(level.at(x, y)));
            high = glm::max(high, glm::dvec4(level.at(x, y)));
          }
      }
      width_sum += high.x - low.x;
      for (int c = 0; c < 4; ++c) {
        const double excess = std::max(low[c] - p[c], p[c] - high[c]);
        worst_excess = std::max(worst_excess, excess);
        EXPECT_LE(excess, 1e-5) << "pixel " << px << "," << py << " channel " << c << ": " << p[c] << " outside ["
                                << low[c] << ", " << high[c] << "]";
      }
    }
  std::printf("%d pixels: worst excess over the footprint's texel range %.3g, mean red range %.3f\n", covered,
              worst_excess, width_sum / covered);
  EXPECT_GT(covered, 1500);
  // The bound is informative: the footprint's ramp values span a small part of [0, 1] (measured
  // a mean red range of 0.180 over 1692 pixels, with no value outside its range at all; the
  // 1e-5 above is float rounding room only).
  EXPECT_LT(width_sum / covered, 0.25);
  // And the filter really differs from trilinear at this angle.
  EXPECT_GT(difference, 1e-3);
}

TEST_F(RasterTest, DepthTestAndIntegerTargetKeepTheNearestTriangle) {
  make_texture(random_mip_chain(4, 1, 1));
  // Far quad (primitives 0,1) over the whole target, near quad (2,3) over the left half.
  std::vector<Vertex> vertices;
  auto add_quad = [&](float x0, float x1, float depth) {
    const std::vector<Vertex> q = {{{x0, -1, depth, 1}, {0, 0}},
                                   {{x1, -1, depth, 1}, {1, 0}},
                                   {{x1, 1, depth, 1}, {1, 1}},
                                   {{x0, 1, depth, 1}, {0, 1}}};
    for (int i : {0, 1, 2, 0, 2, 3}) vertices.push_back(q[i]);
  };
  add_quad(-1, 1, 0.75f);
  add_quad(-1, 0, 0.25f);
  target_.emplace(context(), kSize, kSize, std::vector<vk::Format>{vk::Format::eR32Uint}, true);
  gpu::Buffer vertex_buffer(context(), vertices.size() * sizeof(Vertex), vk::BufferUsageFlagBits::eVertexBuffer,
                            gpu::MemoryUse::Upload);
  vertex_buffer.upload(context(), std::span<const Vertex>(vertices));
  const gpu::GraphicsPipeline pipeline(
      context(),
      gpu::GraphicsPipelineDesc{
          .vertex_shader = "textured_quad.vert",
          .fragment_shader = "primitive_id.frag",
          .color_formats = {vk::Format::eR32Uint},
          .depth_format = vk::Format::eD32Sfloat,
          .vertex_stride = sizeof(Vertex),
          .attributes = {{.location = 0, .binding = 0, .format = vk::Format::eR32G32B32A32Sfloat, .offset = 0},
                         {.location = 1, .binding = 0, .format = vk::Format::eR32G32Sfloat, .offset = 16}},
          .bindings = {}});
  context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target_->begin(cmd);
    pipeline.bind(cmd, gpu::DescriptorWrites(), kSize, kSize);
    cmd.bindVertexBuffers(0, vertex_buffer.handle(), vk::DeviceSize{0});
    cmd.draw(static_cast<uint32_t>(vertices.size()), 1, 0, 0);
    target_->end(cmd);
  });
  const auto ids = target_->read_uint(context(), 0);
  const auto depth = target_->read_depth(context());
  int wrong = 0;
  for (uint32_t y = 0; y < kSize; ++y)
    for (uint32_t x = 0; x < kSize; ++x) {
      const uint32_t id = ids[y * kSize + x];
      const bool left = x < kSize / 2;
      wrong += left ? (id != 3 && id != 4) : (id != 1 && id != 2);
      wrong += std::abs(depth[y * kSize + x] - (left ? 0.25f : 0.75f)) > 1e-7f;
    }
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace rayfold
