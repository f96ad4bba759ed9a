#pragma once
// The gold-standard Monte Carlo distribution ray tracer (thesis 3.1;
// docs/design.md, "Gold rendering and segmentation"): Lambertian + GGX, perfect mirrors,
// dielectrics with Fresnel and Beer attenuation, area (emissive mesh), spherical and point lights
// with soft shadows, a few bounces with Russian roulette, Gaussian-filtered stratified pixel
// samples, fixed seeds: the same scene and settings give the same bits on every run and with any
// thread count.

#include <atomic>
#include <cstdint>
#include <functional>

#include "engine/image/pixel_filter.h"
#include "engine/scene/scene.h"
#include "engine/trace/gold_layers.h"

namespace rayfold {

struct GoldRenderSettings {
  int width = 640;
  int height = 480;
  int samples_per_pixel = 64;  // rounded up to a square for stratification
  int max_bounces = 6;         // path vertices after the first hit
  int roulette_after = 3;      // Russian roulette from this bounce on
  uint64_t seed = 0;           // mixed with the pixel and sample index
  unsigned threads = 0;        // 0: all cores
  PixelFilter filter;
};

struct GoldRenderStats {
  uint64_t primary_rays = 0;
  uint64_t secondary_rays = 0;  // bounces
  uint64_t shadow_rays = 0;     // light-sampling occlusion tests
  double seconds = 0.0;
  unsigned threads = 1;
  uint64_t total_rays() const { return primary_rays + secondary_rays + shadow_rays; }
};

// Renders `scene` as it is posed now (Scene::world) from `camera`. `progress`, if set, is
// called with the number of finished tiles from worker threads.
GoldLayers render_gold(const Scene& scene, const Camera& camera, const GoldRenderSettings& settings,
                       GoldRenderStats* stats = nullptr, const std::function<void(uint64_t)>& progress = {});

}  // namespace rayfold
