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
#include <vector>

#include "engine/image/pixel_filter.h"
#include "engine/scene/scene.h"
#include "engine/trace/gold_layers.h"

namespace rayfold {

// An object whose environment-map layers are rendered (docs/layers.md, version 2), with the
// objects near it whose reflections in it belong to its local layer (itself is always local).
struct ReflectorSettings {
  int object = -1;        // into Scene::objects
  std::vector<int> near;  // likewise
};

struct GoldRenderSettings {
  int width = 640;
  int height = 480;
  int samples_per_pixel = 64;  // Owen-scrambled Sobol points (sampling.h): powers of two are the most even
  int max_bounces = 6;         // path vertices after the first hit
  int roulette_after = 3;      // Russian roulette from this bounce on
  uint64_t seed = 0;           // mixed with the pixel and sample index
  unsigned threads = 0;        // 0: all cores
  PixelFilter filter;

  // Firefly control, as Blender Cycles offers it (docs/layers.md, "Clamping"): a camera sample's
  // contribution whose channel sum exceeds the limit is scaled down to it. Direct: light reaching
  // the first hit from an emitter, and emission seen directly; indirect: every longer path.
  // 0 turns a clamp off. Defaults are Cycles': direct off, indirect 10.
  float clamp_direct = 0.0f;
  float clamp_indirect = 10.0f;
  // Adaptive sampling (docs/layers.md, "Adaptive sampling"): a pixel stops once it has at least
  // min_samples and its error estimate — Cycles' definition, the difference between the mean of
  // all its samples and of every second one, over the square root of the mean, over Cycles' 5 —
  // is below the threshold there and at its eight neighbours; samples_per_pixel is then the most
  // it takes.
  // 0: every pixel takes them all.
  float noise_threshold = 0.0f;
  int min_samples = 16;
  // Next-event estimation on emissive triangles (power-proportional choice, area sampling),
  // weighed against the BSDF sample by multiple importance sampling. Off, emissive meshes are
  // found by BSDF samples alone (for comparison); other lights are always sampled.
  bool sample_emissive_meshes = true;
  // Shadow rays pass through smooth dielectrics, attenuated by their transmission (docs/layers.md,
  // "Shadows through glass"); off, glass is opaque to them.
  bool shadows_through_glass = true;
  // Reflectors get their Fresnel factor and incident light, local and distant, as layers of their
  // own: one more path per camera sample that hits one first, two where that path meets a local
  // object. The other layers are the same bits with or without them.
  std::vector<ReflectorSettings> reflectors;
};

struct GoldRenderStats {
  uint64_t primary_rays = 0;
  uint64_t secondary_rays = 0;  // bounces
  uint64_t shadow_rays = 0;     // light-sampling occlusion tests
  uint64_t camera_samples = 0;  // samples taken over all pixels (fewer than spp × pixels when adaptive)
  // The per-pixel error estimate (as noise_threshold measures it) at the end: mean and 99th
  // percentile over the pixels.
  double noise_mean = 0.0, noise_p99 = 0.0;
  double seconds = 0.0;
  unsigned threads = 1;
  uint64_t total_rays() const { return primary_rays + secondary_rays + shadow_rays; }
};

// Renders `scene` as it is posed now (Scene::world) from `camera`. `progress`, if set, is
// called with the number of finished tiles from worker threads (with adaptive sampling, once
// with all of them at the end).
GoldLayers render_gold(const Scene& scene, const Camera& camera, const GoldRenderSettings& settings,
                       GoldRenderStats* stats = nullptr, const std::function<void(uint64_t)>& progress = {});

}  // namespace rayfold
