// Texture-domain charts (docs/design.md, "Charts", thesis 3.2). The stretch bound is checked against
// the real rasterizer: the object is drawn with its chart, and the texel→pixel Jacobian is
// measured by finite differences of the interpolated texture coordinates between neighbouring
// pixels of one triangle — independently of the analytic per-pixel Jacobians the chart uses.

#include <bit>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <glm/gtc/quaternion.hpp>

#include "engine/gpu/chart_mip_chain.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/render_target.h"
#include "engine/gpu/scene_geometry.h"
#include "engine/infer/chart.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/min_area_rectangle.h"
#include "engine/infer/texel_id_capture.h"
#include "engine/infer/visibility.h"
#include "engine/scene/parameter_space.h"
#include "tests/support/test_meshes.h"
#include "tests/support/test_paths.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

constexpr double kPi = std::numbers::pi;

// ---- meshes --------------------------------------------------------------------------------

// An n×n grid over [-1,1]² in the XZ plane, uv = ((x+1)/2, (z+1)/2).
Mesh plane_mesh(int n) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const float u = float(i) / n, v = float(j) / n;
      m.positions.push_back({2 * u - 1, 0, 2 * v - 1});
      m.normals.push_back({0, 1, 0});
      m.uvs.push_back({u, v});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, d, b, a, c, d});
    }
  return m;
}

// A unit UV sphere with its seam at +X.
Mesh sphere_mesh(int segments, int rings) {
  Mesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const double t = 2 * kPi * i / segments, p = kPi * j / rings;
      const glm::vec3 n(float(std::sin(p) * std::cos(t)), float(std::cos(p)), float(std::sin(p) * std::sin(t)));
      m.positions.push_back(n);
      m.normals.push_back(n);
      m.uvs.push_back({float(i) / segments, float(j) / rings});
    }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const uint32_t a = j * (segments + 1) + i, b = a + 1, c = a + segments + 1, d = c + 1;
      if (j != 0) m.indices.insert(m.indices.end(), {a, b, d});
      if (j != rings - 1) m.indices.insert(m.indices.end(), {a, d, c});
    }
  return m;
}

// ---- scenes --------------------------------------------------------------------------------

glm::quat look_rotation(glm::vec3 eye, glm::vec3 target) {
  return glm::quatLookAt(glm::normalize(target - eye), glm::vec3(0, 1, 0));
}

// Objects at the origin (node k for object k) and a camera on the last node.
Scene make_scene(std::vector<Mesh> meshes, glm::vec3 eye, glm::vec3 target, float yfov = 0.8f) {
  Scene scene;
  for (size_t k = 0; k < meshes.size(); ++k) {
    scene.nodes.push_back({});
    scene.nodes.back().name = "object" + std::to_string(k);
    scene.objects.push_back(
        {.name = "object" + std::to_string(k), .node = int(k), .material = -1, .mesh = std::move(meshes[k])});
  }
  scene.nodes.push_back({});
  scene.nodes.back().name = "camera";
  scene.nodes.back().translation = eye;
  scene.nodes.back().rotation = look_rotation(eye, target);
  scene.cameras.push_back({.name = "camera", .node = int(scene.nodes.size() - 1), .yfov = yfov, .znear = 0.05f});
  scene.update_world_transforms();
  return scene;
}

// Copies of `scene` with the camera moved to each eye, looking at `target`.
std::vector<Scene> camera_block(const Scene& scene, const std::vector<glm::vec3>& eyes, glm::vec3 target) {
  std::vector<Scene> block;
  for (const glm::vec3& eye : eyes) {
    Scene posed = scene;
    Node& camera = posed.nodes[size_t(posed.cameras[0].node)];
    camera.translation = eye;
    camera.rotation = look_rotation(eye, target);
    posed.update_world_transforms();
    block.push_back(std::move(posed));
  }
  return block;
}

std::vector<glm::vec3> orbit(int count, double radius, double height, double first_degrees, double step_degrees) {
  std::vector<glm::vec3> eyes;
  for (int k = 0; k < count; ++k) {
    const double a = glm::radians(first_degrees + k * step_degrees);
    eyes.push_back({float(radius * std::cos(a)), float(height), float(radius * std::sin(a))});
  }
  return eyes;
}

// ---- the chart as the rasterizer draws it ---------------------------------------------------

struct MeasuredStretch {
  double max_singular_value = 0;  // over pixels with a neighbour of the same triangle on both axes
  size_t pixels = 0;
  // Texel coordinates of every covered pixel centre stay inside [lo, hi] of the used region.
  double min_x = INFINITY, min_y = INFINITY, max_x = -INFINITY, max_y = -INFINITY;
};

class ChartTest : public test::VulkanTest {
 protected:
  static constexpr uint32_t kWidth = 160, kHeight = 120;

  // Draws object 0 of each posed scene (its mesh with the chart's branch cut) through object_chart.vert
  // with the chart's transform, and measures the texel→pixel stretch.
  MeasuredStretch measure(const std::vector<Scene>& block, const Chart& chart) {
    Scene cut = block[0];
    cut.objects[0].mesh = gpu::with_branch_cut(cut.objects[0].mesh, chart.mapping);
    const gpu::SceneGeometry geometry(context(), cut);
    struct Push {
      glm::mat4 clip_from_object;
      glm::vec4 row0, row1;
    };
    const gpu::GraphicsPipeline pipeline(context(),
                                         gpu::GraphicsPipelineDesc{.vertex_shader = "object_chart.vert",
                                                                   .fragment_shader = "chart_coordinates.frag",
                                                                   .color_formats = {vk::Format::eR32G32B32A32Sfloat},
                                                                   .depth_format = vk::Format::eD32Sfloat,
                                                                   .vertex_stride = gpu::SceneGeometry::vertex_stride(),
                                                                   .attributes =
                                                                       gpu::SceneGeometry::vertex_attributes(),
                                                                   .bindings = {},
                                                                   .push_constant_bytes = sizeof(Push)});
    gpu::RenderTarget target(context(), kWidth, kHeight, {vk::Format::eR32G32B32A32Sfloat}, true);
    const glm::mat3x2& m = chart.mapping.uv_to_texture;
    MeasuredStretch result;
    for (const Scene& posed : block) {
      const Camera& camera = posed.cameras[0];
      const glm::mat4 clip = posed.projection_matrix(camera, float(kWidth) / kHeight) * posed.view_matrix(camera) *
                             posed.object_to_world(posed.objects[0]);
      context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
        target.begin(cmd);
        pipeline.bind(cmd, gpu::DescriptorWrites(), kWidth, kHeight);
        pipeline.push_constants(cmd, Push{clip, {m[0][0], m[1][0], m[2][0], 0}, {m[0][1], m[1][1], m[2][1], 0}});
        geometry.draw(cmd, 0);
        target.end(cmd);
      });
      const Image image = target.read_rgba(context(), 0);
      auto texel = [&](int x, int y) {
        const glm::vec4 p = image.at(x, y);
        return glm::dvec2(double(p.x) * chart.width, double(p.y) * chart.height);
      };
      auto same = [&](int x, int y, float id) {
        return x >= 0 && y >= 0 && x < int(kWidth) && y < int(kHeight) && image.at(x, y).z == id;
      };
      for (int y = 0; y < int(kHeight); ++y)
        for (int x = 0; x < int(kWidth); ++x) {
          const float id = image.at(x, y).z;
          if (id == 0) continue;
          const glm::dvec2 c = texel(x, y);
          result.min_x = std::min(result.min_x, c.x);
          result.min_y = std::min(result.min_y, c.y);
          result.max_x = std::max(result.max_x, c.x);
          result.max_y = std::max(result.max_y, c.y);
          // Central differences where both neighbours lie in the triangle, one-sided otherwise.
          auto derivative = [&](int dx, int dy) -> std::optional<glm::dvec2> {
            const bool ahead = same(x + dx, y + dy, id), behind = same(x - dx, y - dy, id);
            if (ahead && behind) return 0.5 * (texel(x + dx, y + dy) - texel(x - dx, y - dy));
            if (ahead) return texel(x + dx, y + dy) - c;
            if (behind) return c - texel(x - dx, y - dy);
            return std::nullopt;
          };
          const auto dx = derivative(1, 0), dy = derivative(0, 1);
          if (!dx || !dy) continue;
          // D = ∂texel/∂pixel; the texel→pixel Jacobian is D⁻¹, whose largest singular value is
          // 1/σ_min(D).
          const double a = glm::dot(*dx, *dx), b = glm::dot(*dx, *dy), d = glm::dot(*dy, *dy);
          const double half = 0.5 * (a - d);
          const double smallest = 0.5 * (a + d) - std::sqrt(half * half + b * b);
          const double sigma = smallest > 0 ? 1.0 / std::sqrt(smallest) : INFINITY;
          result.max_singular_value = std::max(result.max_singular_value, sigma);
          ++result.pixels;
        }
    }
    return result;
  }

  // The checks every chart must pass on the rasterizer: the stretch bound on every measurable
  // pixel (finite differences over one pixel carry ~1% of the perspective's curvature), and the
  // visible texture inside the used region with its margin.
  MeasuredStretch expect_bounded(const std::vector<Scene>& block, const Chart& chart, const ChartSettings& settings) {
    const MeasuredStretch m = measure(block, chart);
    EXPECT_GT(m.pixels, 500u);
    EXPECT_LE(chart.max_singular_value, settings.max_singular_value);
    EXPECT_LE(m.max_singular_value, settings.max_singular_value * 1.02);
    EXPECT_NEAR(m.max_singular_value, chart.max_singular_value, 0.03 * chart.max_singular_value);
    if (!chart.mapping.wraps_u) {
      EXPECT_GE(m.min_x, settings.margin_texels - 1e-3);
      EXPECT_LE(m.max_x, chart.used_width - settings.margin_texels + 1e-3);
    }
    if (!chart.mapping.wraps_v) {
      EXPECT_GE(m.min_y, settings.margin_texels - 1e-3);
      EXPECT_LE(m.max_y, chart.used_height - settings.margin_texels + 1e-3);
    }
    EXPECT_TRUE(std::has_single_bit(chart.width) && std::has_single_bit(chart.height));
    EXPECT_LE(chart.used_width, chart.width);
    EXPECT_LE(chart.used_height, chart.height);
    RecordProperty("chart",
                   fmt::format("{}x{} used {}x{}, max singular value {:.4f} (measured {:.4f} on {} pixels), "
                               "{} visible triangles",
                               chart.width, chart.height, chart.used_width, chart.used_height, chart.max_singular_value,
                               m.max_singular_value, m.pixels, chart.visible_triangles));
    return m;
  }

  // The u-extent, after the chart's cut, of the triangles object 0 shows over the block.
  double visible_u_range(const std::vector<Scene>& block, const Chart& chart) {
    TriangleIdRaster raster(context(), block[0]);
    const Mesh& mesh = block[0].objects[0].mesh;
    double lo = INFINITY, hi = -INFINITY;
    for (const Scene& posed : block) {
      const TriangleIdImage ids = raster.render(posed, posed.cameras[0], kWidth, kHeight);
      for (uint32_t id : ids.ids) {
        if (id == 0 || raster.numbering().object_of(id) != 0) continue;
        const uint32_t t = raster.numbering().primitive_of(id, 0);
        for (int k = 0; k < 3; ++k) {
          const float u = chart.mapping.cut_uv(mesh.uvs[mesh.indices[3 * t + k]]).x;
          lo = std::min(lo, double(u));
          hi = std::max(hi, double(u));
        }
      }
    }
    return hi - lo;
  }
};

// ---- the stretch bound ----------------------------------------------------------------------

TEST_F(ChartTest, JacobianBoundHoldsOnAnObliquePlane) {
  const Scene scene = make_scene({plane_mesh(8)}, {0.0f, 1.1f, 2.4f}, {0, 0, 0});
  // Three viewpoints of one block, from a grazing 25° to a steeper one.
  const std::vector<Scene> block =
      camera_block(scene, {{0.0f, 1.1f, 2.4f}, {0.6f, 1.4f, 2.0f}, {-0.4f, 0.9f, 2.6f}}, {0, 0, 0});
  const ChartSettings settings;
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight, settings);
  ASSERT_EQ(chart.visible_triangles, 128u);
  EXPECT_FALSE(chart.mapping.wraps_u || chart.mapping.wraps_v || chart.mapping.cut_u || chart.mapping.cut_v);
  expect_bounded(block, chart, settings);
}

TEST_F(ChartTest, JacobianBoundHoldsOnASphereWithAConfigurableThreshold) {
  const Scene scene = make_scene({sphere_mesh(48, 24)}, {0.5f, 0.8f, 3.0f}, {0, 0, 0});
  const std::vector<Scene> block = camera_block(scene, orbit(3, 3.0, 0.8, 80, 20), {0, 0, 0});
  for (double bound : {1.25, 2.0}) {
    ChartSettings settings;
    settings.max_singular_value = bound;
    const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight, settings);
    ASSERT_GT(chart.visible_triangles, 0u);
    // The seam at +X faces away from these eyes (around +Z): the visible half has a gap to cut in.
    EXPECT_TRUE(chart.mapping.cut_u);
    EXPECT_FALSE(chart.mapping.wraps_u || chart.mapping.wraps_v || chart.mapping.cut_v);
    const MeasuredStretch m = expect_bounded(block, chart, settings);
    RecordProperty(fmt::format("bound_{}", bound),
                   fmt::format("{}x{} used {}x{}, cut at u = {:.4f}, max singular value {:.4f} (measured {:.4f})",
                               chart.width, chart.height, chart.used_width, chart.used_height, chart.mapping.cut.x,
                               chart.max_singular_value, m.max_singular_value));
  }
}

TEST_F(ChartTest, JacobianBoundHoldsOnACylinderAllAround) {
  const Scene scene = make_scene({test::cylinder_mesh(64, 4)}, {3.0f, 0.6f, 0.0f}, {0, 0, 0});
  const std::vector<Scene> block = camera_block(scene, orbit(8, 3.0, 0.6, 0, 45), {0, 0, 0});
  const ChartSettings settings;
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight, settings);
  expect_bounded(block, chart, settings);
}

// ---- the branch cut -------------------------------------------------------------------------

TEST_F(ChartTest, CylinderSeamMovesIntoTheGapOfTheVisibleSide) {
  // The eye looks straight at the seam (+X), so the visible half is u ∈ [0, 0.22] ∪ [0.78, 1].
  const Scene scene = make_scene({test::cylinder_mesh(64, 4)}, {3.0f, 0.6f, 0.0f}, {0, 0, 0});
  const std::vector<Scene> block = camera_block(scene, orbit(3, 3.0, 0.0, -10, 10), {0, 0, 0});
  ASSERT_TRUE(detect_texture_wrap(scene.objects[0].mesh).u);
  const ChartSettings settings;
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight, settings);
  ASSERT_GT(chart.visible_triangles, 0u);
  EXPECT_TRUE(chart.mapping.cut_u);
  EXPECT_FALSE(chart.mapping.wraps_u);
  EXPECT_FALSE(chart.mapping.cut_v || chart.mapping.wraps_v);
  EXPECT_NEAR(chart.mapping.cut.x, 0.5, 0.06);  // the middle of the hidden back
  Chart uncut = chart;
  uncut.mapping.cut_u = false;
  const double before = visible_u_range(block, uncut), after = visible_u_range(block, chart);
  RecordProperty("visible_u_range", fmt::format("{:.4f} before the cut, {:.4f} after; cut at u = {:.4f}", before, after,
                                                chart.mapping.cut.x));
  EXPECT_GT(before, 0.95);
  // From 3 radii away ±(acos(1/6) + 10°) of the circle shows: 0.50 of it, plus a triangle each side.
  EXPECT_LT(after, 0.55);
  expect_bounded(block, chart, settings);
}

TEST_F(ChartTest, CylinderStaysWrappedWhenTheWholeCircumferenceIsSeen) {
  const Scene scene = make_scene({test::cylinder_mesh(64, 4)}, {3.0f, 0.6f, 0.0f}, {0, 0, 0});
  const std::vector<Scene> block = camera_block(scene, orbit(8, 3.0, 0.6, 0, 45), {0, 0, 0});
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight);
  EXPECT_TRUE(chart.mapping.wraps_u);
  EXPECT_FALSE(chart.mapping.cut_u);
  EXPECT_FALSE(chart.mapping.wraps_v);
  // Along a wrapping axis only scale: one period of u is the whole texture width.
  EXPECT_FLOAT_EQ(chart.mapping.uv_to_texture[0][0], 1.0f);
  EXPECT_FLOAT_EQ(chart.mapping.uv_to_texture[1][0], 0.0f);
  EXPECT_FLOAT_EQ(chart.mapping.uv_to_texture[2][0], 0.0f);
  EXPECT_FLOAT_EQ(chart.mapping.uv_to_texture[0][1], 0.0f);
  EXPECT_EQ(chart.used_width, chart.width);
  RecordProperty("chart",
                 fmt::format("{}x{} used {}x{}", chart.width, chart.height, chart.used_width, chart.used_height));
}

TEST(TextureWrap, DetectedFromDuplicatedSeams) {
  const TextureWrap cylinder = detect_texture_wrap(test::cylinder_mesh(32, 3));
  EXPECT_TRUE(cylinder.u);
  EXPECT_FALSE(cylinder.v);
  const TextureWrap sphere = detect_texture_wrap(sphere_mesh(32, 16));
  EXPECT_TRUE(sphere.u);
  EXPECT_FALSE(sphere.v);
  const TextureWrap plane = detect_texture_wrap(plane_mesh(4));
  EXPECT_FALSE(plane.u || plane.v);
}

TEST(BranchCut, LargestGapOnTheCircle) {
  // Interior gap 0.4 against 0.3 across the seam: cut in the middle of the interior one.
  EXPECT_NEAR(*branch_cut_position({{0.1, 0.3}, {0.7, 0.8}, {0.15, 0.2}}, 0.0, 1e-5), 0.5, 1e-12);
  // The seam's gap is the largest (0.5): the cut stays at the period's start, moving nothing.
  EXPECT_NEAR(*branch_cut_position({{0.3, 0.5}, {0.5, 0.8}}, 0.0, 1e-5), 0.0, 1e-12);
  // Everything visible: no gap, the dimension keeps wrapping.
  EXPECT_FALSE(branch_cut_position({{0.0, 0.4}, {0.35, 0.7}, {0.7, 1.0}}, 0.0, 1e-5).has_value());
}

// ---- the minimum-area rectangle -------------------------------------------------------------

TEST(MinAreaRectangle, OfARotatedSquareIsTheSquare) {
  const double angle = glm::radians(30.0), side = 2.0;
  const glm::dvec2 e1(std::cos(angle), std::sin(angle)), e2(-e1.y, e1.x), centre(0.3, -1.7);
  std::vector<glm::dvec2> points;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-0.5, 0.5);
  for (int i = 0; i < 200; ++i) points.push_back(centre + side * (uniform(rng) * e1 + uniform(rng) * e2));
  for (double a : {-0.5, 0.5})
    for (double b : {-0.5, 0.5}) points.push_back(centre + side * (a * e1 + b * e2));
  const OrientedRectangle r = min_area_rectangle(points);
  RecordProperty("rectangle", fmt::format("angle {:.9f} rad, {:.9f} x {:.9f}", r.angle, r.size().x, r.size().y));
  EXPECT_NEAR(r.area(), side * side, 1e-9);
  EXPECT_NEAR(r.size().x, side, 1e-9);
  EXPECT_NEAR(r.size().y, side, 1e-9);
  EXPECT_NEAR(r.angle, angle, 1e-9);
  // The bounding box at angle 0 would be (cos 30° + sin 30°)² = 1.87 times larger.
  const std::vector<glm::dvec2> axis_aligned = {{0, 0}, {3, 0}, {3, 1}, {0, 1}, {1.5, 0.5}};
  EXPECT_EQ(min_area_rectangle(axis_aligned).angle, 0.0);
}

TEST_F(ChartTest, RotatedTextureIsTurnedOntoItsRectangle) {
  // A fronto-parallel plane whose uvs are a square turned by 30°: the chart must undo the turn.
  Mesh mesh = plane_mesh(4);
  const double angle = glm::radians(30.0);
  for (glm::vec2& uv : mesh.uvs) {
    const glm::dvec2 p = glm::dvec2(uv) - 0.5;
    uv = glm::vec2(0.5 + 0.6 * (std::cos(angle) * p.x - std::sin(angle) * p.y),
                   0.5 + 0.6 * (std::sin(angle) * p.x + std::cos(angle) * p.y));
  }
  for (glm::vec3& p : mesh.positions) p = {p.x, p.z, 0.0f};  // into the XY plane, facing +Z
  const Scene scene = make_scene({mesh}, {0, 0, 3}, {0, 0, 0});
  const std::vector<Scene> block = {scene};
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight);
  // The plane spans 2 / (2·3·tan 0.4) of the image height: 94.6 pixels a side.
  const double side = 2.0 / (2 * 3 * std::tan(0.4)) * kHeight;
  RecordProperty("used", fmt::format("{}x{} for a {:.2f}-pixel square", chart.used_width, chart.used_height, side));
  EXPECT_EQ(chart.used_width, chart.used_height);
  EXPECT_NEAR(double(chart.used_width), side + 1, 1.0);
  expect_bounded(block, chart, ChartSettings{});
}

// ---- resolution -----------------------------------------------------------------------------

TEST_F(ChartTest, ResolutionIsTheUsedRectangleInsideTheNextPowerOfTwo) {
  // A fronto-parallel 100.3 × 60.3-pixel rectangle: the isometric map is exact (one texel a
  // pixel, stretch 1 everywhere), so the used region is the rectangle plus two half-texel margins.
  const double distance = 3.0, pixels_per_unit = kHeight / (2 * distance * std::tan(0.4));
  const double wide = 100.3, high = 60.3;
  Mesh mesh = plane_mesh(2);
  for (glm::vec3& p : mesh.positions)
    p = {float(p.x * 0.5 * wide / pixels_per_unit), float(p.z * 0.5 * high / pixels_per_unit), 0.0f};
  const Scene scene = make_scene({mesh}, {0, 0, float(distance)}, {0, 0, 0});
  const std::vector<Scene> block = {scene};
  ChartBuilder builder(context(), scene, kWidth, kHeight);
  builder.add_sample(scene, scene.cameras[0]);

  const Chart full = builder.chart(0);
  EXPECT_EQ(full.used_width, 102u);  // ⌈100.3 + 1⌉
  EXPECT_EQ(full.used_height, 62u);  // ⌈60.3 + 1⌉
  EXPECT_EQ(full.width, 128u);
  EXPECT_EQ(full.height, 64u);
  EXPECT_NEAR(full.max_singular_value, 1.0, 1e-3);

  ChartSettings reduced;
  reduced.reduction_exponent = 1;  // half the texels per axis
  const Chart half = builder.chart(0, reduced);
  EXPECT_EQ(half.used_width, 52u);   // ⌈50.15 + 1⌉
  EXPECT_EQ(half.used_height, 32u);  // ⌈30.15 + 1⌉
  EXPECT_EQ(half.width, 64u);
  EXPECT_EQ(half.height, 32u);
  EXPECT_NEAR(half.max_singular_value, 2.0, 2e-3);

  ChartSettings capped;
  capped.max_texture_size = 64;
  const Chart small = builder.chart(0, capped);
  EXPECT_LE(small.width, 64u);
  EXPECT_LE(small.used_width, 64u);
  EXPECT_GT(small.max_singular_value, 1.25);  // the cap wins over the bound, and says so
  RecordProperty(
      "charts",
      fmt::format(
          "full {}x{} used {}x{}; reduced {}x{} used {}x{} (stretch {:.4f}); capped {}x{} used {}x{} (stretch {:.4f})",
          full.width, full.height, full.used_width, full.used_height, half.width, half.height, half.used_width,
          half.used_height, half.max_singular_value, small.width, small.height, small.used_width, small.used_height,
          small.max_singular_value));
  expect_bounded(block, full, ChartSettings{});
}

// The texel cap in ChartSettings against the loop it replaced (rebuilding the whole chart with
// one more halving while the used texels exceed the cap times the pixels covered per sample),
// on every object of the small demo's first block, at the cap infer uses by default.
TEST_F(ChartTest, TexelCapGivesTheChartOfRepeatedHalvingsOnTheDemo) {
  ParameterSpace space = ParameterSpace::load(test::source_dir() / "assets/demo/space-small.json");
  const Scene base = space.load_scene();
  const uint32_t width = uint32_t(space.image().width), height = uint32_t(space.image().height);
  ChartBuilder builder(context(), base, width, height);
  const std::vector<size_t> samples = space.block_samples(0);
  for (size_t s : samples) {
    Scene posed = base;
    space.apply(posed, s);
    builder.add_sample(posed, posed.cameras.at(size_t(space.camera_index())));
  }
  constexpr double kCap = 4.0;
  int charted = 0, reduced = 0;
  for (size_t o = 0; o < base.objects.size(); ++o) {
    SCOPED_TRACE(base.objects[o].name);
    ChartSettings settings;
    Chart expected = builder.chart(o, settings);
    const double pixels = double(expected.covered_pixels) / double(samples.size());
    while (expected.visible_triangles > 0 && pixels > 0 &&
           double(expected.used_width) * expected.used_height > kCap * pixels && expected.width > 1 &&
           expected.height > 1 && settings.reduction_exponent < 16) {
      ++settings.reduction_exponent;
      expected = builder.chart(o, settings);
    }
    ChartSettings capped;
    capped.max_texels_per_pixel = kCap;
    const Chart chart = builder.chart(o, capped);
    EXPECT_EQ(chart.visible_triangles, expected.visible_triangles);
    if (expected.visible_triangles == 0) continue;
    ++charted;
    reduced += settings.reduction_exponent > 0;
    EXPECT_EQ(chart.reduction_exponent, settings.reduction_exponent);
    EXPECT_EQ(chart.width, expected.width);
    EXPECT_EQ(chart.height, expected.height);
    EXPECT_EQ(chart.used_width, expected.used_width);
    EXPECT_EQ(chart.used_height, expected.used_height);
    EXPECT_EQ(chart.max_singular_value, expected.max_singular_value);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(chart.mapping.uv_to_texture[c], expected.mapping.uv_to_texture[c]) << c;
    EXPECT_EQ(chart.mapping.cut, expected.mapping.cut);
    EXPECT_EQ(chart.mapping.wraps_u, expected.mapping.wraps_u);
    EXPECT_EQ(chart.mapping.wraps_v, expected.mapping.wraps_v);
  }
  RecordProperty("objects", fmt::format("{} charted, {} reduced by the cap", charted, reduced));
  EXPECT_GE(charted, 6) << "the demo's objects but the ceiling are in view";
  EXPECT_GE(reduced, 1) << "the cap must bind on some object, or this compares nothing";
}

// ---- MIP levels of used regions -------------------------------------------------------------

TEST(UsedRegionMips, OddLevelsReplicateTheBorderSoUndefinedTexelsNeverFilterIn) {
  // A 5×3 used region in an 8×4 texture; the undefined texels are NaN, so any that filtered in
  // would show.
  Image level0(8, 4, glm::vec4(NAN));
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) level0.at(x, y) = {uniform(rng), uniform(rng), uniform(rng), 1.0f};
  const std::vector<Image> chain = gpu::build_used_region_mips(level0, 5, 3);
  ASSERT_EQ(chain.size(), 4u);
  const int sizes[4][2] = {{8, 4}, {4, 2}, {2, 1}, {1, 1}};
  const int used[4][2] = {{5, 3}, {3, 2}, {2, 1}, {1, 1}};
  for (size_t l = 0; l < chain.size(); ++l) {
    EXPECT_EQ(chain[l].width(), sizes[l][0]);
    EXPECT_EQ(chain[l].height(), sizes[l][1]);
    EXPECT_EQ(int(gpu::used_mip_size(5, uint32_t(l))), used[l][0]);
    EXPECT_EQ(int(gpu::used_mip_size(3, uint32_t(l))), used[l][1]);
    for (const glm::vec4& p : chain[l].pixels()) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.w)) << "level " << l;
  }
  // Each coarser used texel is the mean of the finer level's used texels under it, a missing
  // row or column standing in for by the last used one.
  double worst = 0;
  for (size_t l = 1; l < chain.size(); ++l)
    for (int y = 0; y < used[l][1]; ++y)
      for (int x = 0; x < used[l][0]; ++x) {
        glm::dvec4 sum(0.0);
        for (int j = 0; j < 2; ++j)
          for (int i = 0; i < 2; ++i)
            sum += glm::dvec4(
                chain[l - 1].at(std::min(2 * x + i, used[l - 1][0] - 1), std::min(2 * y + j, used[l - 1][1] - 1)));
        const glm::dvec4 d = glm::abs(sum / 4.0 - glm::dvec4(chain[l].at(x, y)));
        worst = std::max({worst, d.x, d.y, d.z, d.w});
      }
  EXPECT_LT(worst, 1e-6);
  // Level 1's last column lies over level 0's fifth column only: the odd size replicated.
  for (int y = 0; y < 2; ++y) {
    const int y0 = 2 * y, y1 = std::min(2 * y + 1, 2);
    const glm::vec4 expected = 0.5f * (level0.at(4, y0) + level0.at(4, y1));
    EXPECT_NEAR(chain[1].at(2, y).x, expected.x, 1e-6);
  }
  // Outside the used region a level repeats its border.
  EXPECT_EQ(chain[0].at(7, 3), chain[0].at(4, 2));
  EXPECT_EQ(chain[1].at(3, 1), chain[1].at(2, 1));
}

// ---- bad input ------------------------------------------------------------------------------

// A plane with two visible triangles above it that have no texture area: one with collinear
// uvs, one with all three equal.
Mesh plane_with_degenerate_uv_triangles() {
  Mesh mesh = plane_mesh(4);
  // Two visible triangles above the plane: one with collinear uvs, one with all three equal.
  const auto base = uint32_t(mesh.positions.size());
  const glm::vec3 corners[6] = {{-0.5f, 0.3f, 0.0f},  {0.5f, 0.3f, 0.0f},  {0.0f, 0.3f, 0.6f},
                                {-0.5f, 0.5f, -0.6f}, {0.5f, 0.5f, -0.6f}, {0.0f, 0.5f, -0.1f}};
  const glm::vec2 uvs[6] = {{0.1f, 0.1f}, {0.5f, 0.5f}, {0.9f, 0.9f}, {0.3f, 0.3f}, {0.3f, 0.3f}, {0.3f, 0.3f}};
  for (int k = 0; k < 6; ++k) {
    mesh.positions.push_back(corners[k]);
    mesh.normals.push_back({0, 1, 0});
    mesh.uvs.push_back(uvs[k]);
    mesh.indices.push_back(base + uint32_t(k));
  }
  return mesh;
}

TEST_F(ChartTest, DegenerateUvTrianglesDoNotProduceNaN) {
  const Scene scene = make_scene({plane_with_degenerate_uv_triangles()}, {0.0f, 2.0f, 2.0f}, {0, 0, 0});
  const std::vector<Scene> block = {scene};
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight);
  EXPECT_EQ(chart.degenerate_triangles, 2u);
  EXPECT_GT(chart.visible_triangles, 2u);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 2; ++r) EXPECT_TRUE(std::isfinite(chart.mapping.uv_to_texture[c][r])) << c << "," << r;
  EXPECT_TRUE(std::isfinite(chart.max_singular_value));
  EXPECT_LE(chart.max_singular_value, 1.25);
  EXPECT_GT(chart.width, 1u);
  EXPECT_LE(chart.width, 1024u);
}

TEST_F(ChartTest, DegenerateUvTrianglesDoNotBreakTheSolve) {
  // Their pixels all read one texel (or one line of texels); the system stays consistent, so
  // the solve must still reproduce a picture that a texture can make, with every texel finite.
  const Scene scene = make_scene({plane_with_degenerate_uv_triangles()}, {0.0f, 2.0f, 2.0f}, {0, 0, 0});
  const std::vector<Scene> block = {scene};
  const Chart chart = compute_chart(context(), scene, 0, block, scene.cameras[0], kWidth, kHeight);
  ASSERT_EQ(chart.degenerate_triangles, 2u);
  TexelIdCapture capture(context(), scene);
  const CaptureRequest request{.object = 0,
                               .texture_width = chart.width,
                               .texture_height = chart.height,
                               .filter = gpu::FilterMode::Trilinear,
                               .image_width = kWidth,
                               .image_height = kHeight,
                               .uv_transform = chart.mapping.uv_to_texture};
  const RenderingMatrix A = capture.capture(scene, scene.cameras[0], request);
  ASSERT_GT(A.rows(), 1000u);
  // A smooth texture in [0.2, 0.8], MIP levels included, rendered through the pipeline.
  const TexelLayout& layout = A.texels;
  std::vector<glm::vec4> truth(layout.texel_count());
  for (uint32_t l = 0; l < layout.levels; ++l)
    for (uint32_t y = 0; y < layout.level_height(l); ++y)
      for (uint32_t x = 0; x < layout.level_width(l); ++x) {
        const float u = (x + 0.5f) / layout.level_width(l), v = (y + 0.5f) / layout.level_height(l);
        truth[layout.column(l, x, y)] =
            glm::vec4(0.5f + 0.3f * std::sin(6 * u), 0.5f + 0.3f * std::cos(5 * v), 0.5f, 1.0f);
      }
  const Image rendered = capture.render_textured(scene, scene.cameras[0], request, truth);
  std::vector<glm::vec3> b;
  for (uint32_t p : A.row_pixel) b.push_back(glm::vec3(rendered.pixels()[p]));
  const SolveResult result = solve_textures(context(), A, b, SolveSettings{});
  ASSERT_EQ(result.texels.size(), size_t(layout.texel_count()));
  for (const glm::vec3& t : result.texels) ASSERT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z));
  const std::vector<glm::vec3> ax = A.multiply(result.texels);
  double sum = 0;
  for (size_t r = 0; r < ax.size(); ++r) sum += glm::dot(glm::dvec3(ax[r] - b[r]), glm::dvec3(ax[r] - b[r]));
  const double rms = std::sqrt(sum / (3.0 * double(ax.size())));
  RecordProperty("rms", std::to_string(rms));
  // The pyramidal term pulls a little against the data (measured 5.5e-4); 5e-3 is 1/120 of the
  // texture's range.
  EXPECT_LT(rms, 5e-3);
}

TEST_F(ChartTest, AnObjectNoSampleSeesHasNoVisibleTriangles) {
  // The second plane sits behind the camera.
  Mesh hidden = plane_mesh(2);
  for (glm::vec3& p : hidden.positions) p += glm::vec3(0, 0, 6);
  const Scene scene = make_scene({plane_mesh(2), hidden}, {0.0f, 1.0f, 2.5f}, {0, 0, 0});
  const std::vector<Scene> block = {scene};
  ChartBuilder builder(context(), scene, kWidth, kHeight);
  builder.add_sample(scene, scene.cameras[0]);
  EXPECT_GT(builder.chart(0).visible_triangles, 0u);
  const Chart chart = builder.chart(1);
  EXPECT_EQ(chart.visible_triangles, 0u);
  EXPECT_EQ(chart.covered_pixels, 0u);
}

}  // namespace
}  // namespace rayfold
