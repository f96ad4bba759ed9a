#include "engine/infer/forward_mapping.h"
#include "engine/infer/rendering_matrix.h"

#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "engine/image/metrics.h"
#include "engine/infer/texel_id_capture.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

Scene tilted_plane() {
  Scene scene;
  Mesh plane;
  plane.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
  plane.normals.assign(4, {0, 1, 0});
  plane.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  plane.indices = {0, 2, 1, 0, 3, 2};
  scene.nodes.resize(2);
  scene.nodes[0].name = "plane";
  scene.nodes[1].name = "camera";
  scene.nodes[1].translation = {0.0f, 1.6f, 1.6f};
  scene.nodes[1].rotation = glm::angleAxis(glm::radians(-45.0f), glm::vec3(1, 0, 0));
  scene.objects.push_back({.name = "plane", .node = 0, .material = -1, .mesh = plane});
  scene.cameras.push_back(
      {.name = "camera", .node = 1, .yfov = 0.8f, .aspect_ratio = 0.0f, .znear = 0.05f, .zfar = 0.0f});
  scene.update_world_transforms();
  return scene;
}

using ForwardMapping = test::VulkanTest;

TEST_F(ForwardMapping, RecoversASmoothTextureAndKeepsConstantsExact) {
  const Scene scene = tilted_plane();
  TexelIdCapture capture(context(), scene);
  CaptureRequest request{.object = 0,
                         .texture_width = 32,
                         .texture_height = 32,
                         .filter = gpu::FilterMode::Bilinear,
                         .image_width = 160,
                         .image_height = 120};
  const RenderingMatrix A = capture.capture(scene, scene.cameras[0], request);
  const TexelLayout layout = TexelLayout::full_chain(32, 32);

  // A smooth texture: what forward mapping is good at. Its level 0 rendered through A.
  std::vector<glm::vec4> truth(layout.texel_count(), glm::vec4(0.0f));
  for (uint32_t y = 0; y < 32; ++y)
    for (uint32_t x = 0; x < 32; ++x)
      truth[layout.column(0, x, y)] = {0.5f + 0.4f * std::sin(x * 0.2f), 0.5f + 0.4f * std::cos(y * 0.15f), 0.3f, 1.0f};
  Image segmented(160, 120), constant(160, 120);
  for (size_t r = 0; r < A.rows(); ++r) {
    glm::vec4 v(0.0f);
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) v += A.weight[e] * truth[A.column[e]];
    segmented.pixels()[A.row_pixel[r]] = glm::vec4(glm::vec3(v), 1.0f);
    constant.pixels()[A.row_pixel[r]] = glm::vec4(0.25f, 0.5f, 0.75f, 1.0f);
  }

  const auto flat = forward_map(A, constant, layout);
  double worst = 0;
  for (const auto& t : flat) worst = std::max({worst, std::abs(t.x - 0.25), std::abs(t.y - 0.5), std::abs(t.z - 0.75)});
  EXPECT_LT(worst, 1e-5) << "a constant image maps to a constant texture, holes and MIP levels included";

  const auto mapped = forward_map(A, segmented, layout);
  Image rendered(160, 120), reference(160, 120);
  for (size_t r = 0; r < A.rows(); ++r) {
    glm::vec4 v(0.0f);
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) v += A.weight[e] * mapped[A.column[e]];
    rendered.pixels()[A.row_pixel[r]] = glm::vec4(glm::vec3(v), 1.0f);
    reference.pixels()[A.row_pixel[r]] = segmented.pixels()[A.row_pixel[r]];
  }
  const double psnr = psnr_db(rendered, reference);
  RecordProperty("psnr_db", std::to_string(psnr));
  EXPECT_GT(psnr, 30.0);
}

// Which level-0 texels a matrix sees, and how finely: a texel used at level 0 is 0, the block
// under a used level-2 texel is 2 (where no finer use overrides it), the margin grows each
// block, and the rest is unseen.
TEST(RenderingMatrix, Level0FinestLevelsMarkUsedBlocksGrownByTheMargin) {
  RenderingMatrix a;
  a.image_width = 4;
  a.image_height = 1;
  a.texels = TexelLayout::full_chain(16, 16);
  // Row 0 uses level-0 texel (1, 1); row 1 level-2 texel (3, 3), i.e. level-0 block 12..15;
  // row 2 a zero weight on level-0 texel (8, 0), which uses nothing.
  a.row_pixel = {0, 1, 2};
  a.row_start = {0, 1, 2, 3};
  a.column = {a.texels.column(0, 1, 1), a.texels.column(2, 3, 3), a.texels.column(0, 8, 0)};
  a.weight = {1.0f, 0.5f, 0.0f};
  const std::vector<uint8_t> tight = level0_finest_levels(a, 0);
  const std::vector<uint8_t> grown = level0_finest_levels(a, 1);
  ASSERT_EQ(tight.size(), 256u);
  auto at = [](const std::vector<uint8_t>& v, int x, int y) { return int(v[size_t(y * 16 + x)]); };
  int seen = 0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool in_block = x >= 12 && y >= 12;
      const int expected = x == 1 && y == 1 ? 0 : in_block ? 2 : int(kUnseenLevel);
      ASSERT_EQ(at(tight, x, y), expected) << x << ", " << y;
      seen += at(tight, x, y) != int(kUnseenLevel);
    }
  EXPECT_EQ(seen, 1 + 16);
  // A margin of 1: texel (1, 1) grows to 0..2 × 0..2 at level 0; the block to 11..15.
  EXPECT_EQ(at(grown, 0, 0), 0);
  EXPECT_EQ(at(grown, 2, 2), 0);
  EXPECT_EQ(at(grown, 3, 3), int(kUnseenLevel));
  EXPECT_EQ(at(grown, 11, 11), 2);
  EXPECT_EQ(at(grown, 10, 11), int(kUnseenLevel));
  EXPECT_EQ(at(grown, 8, 0), int(kUnseenLevel)) << "a zero weight uses nothing";
}

}  // namespace
}  // namespace rayfold
