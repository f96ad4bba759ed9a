// The demo scene through render_gold: sample 0 of the small space at a small size.

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_renderer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(GoldDemo, SampleZeroIsFiniteLitAndCoversEveryVisibleObject) {
  ParameterSpace space = ParameterSpace::load(test::source_dir() / "assets/demo/space-small.json");
  Scene scene = space.load_scene();
  space.apply(scene, 0);
  GoldRenderSettings settings;
  settings.width = 80;
  settings.height = 60;
  settings.samples_per_pixel = 4;
  settings.threads = 2;
  GoldRenderStats stats;
  const GoldLayers layers =
      render_gold(scene, scene.cameras.at(static_cast<size_t>(space.camera_index())), settings, &stats);

  double sum = 0.0;
  for (const glm::vec4& p : layers.combined.pixels()) {
    ASSERT_TRUE(std::isfinite(p.r) && std::isfinite(p.g) && std::isfinite(p.b));
    ASSERT_GE(std::min({p.r, p.g, p.b}), 0.0f);
    sum += (p.r + p.g + p.b) / 3.0;
  }
  const double mean = sum / static_cast<double>(layers.combined.pixel_count());
  RecordProperty("demo_mean_radiance", std::to_string(mean));
  EXPECT_GT(mean, 0.01) << "the room is lit";

  // The assets README: every object but the ceiling is in view from the camera's arc.
  for (const ObjectLayers& o : layers.objects) {
    double coverage = 0.0;
    for (const glm::vec4& c : o.coverage.pixels()) coverage += c.r;
    if (o.name == "ceiling") continue;
    EXPECT_GT(coverage, 0.0) << o.name << " is visible but has no coverage";
  }
  EXPECT_EQ(stats.primary_rays, 80u * 60u * 4u);
}

}  // namespace
}  // namespace rayfold
