#pragma once
// Texture inference of one parameter block's objects (docs/design.md, "Rendering matrix and
// capture" to "Baselines"), one diffuse group at a time. Observing an object at a sample captures
// its rendering matrix at the supersampled resolution, filters it to display pixels, keeps the
// rows its gold coverage lets constrain it and segments its gold layers there. Solving the group
// then fits the specular layer per sample and the view-independent diffuse layer once from every
// viewpoint stacked (eq. 3.7), each warm-started from the block's previous solve of that object.
// The forward-mapping baseline, and any texture found elsewhere (the ray-traced one, which infer
// cannot make: trace is its sibling), are measured through the same rows.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/gpu/context.h"
#include "engine/gpu/filter_mode.h"
#include "engine/image/image.h"
#include "engine/infer/chart.h"
#include "engine/infer/rendering_matrix.h"
#include "engine/scene/scene.h"

namespace rayfold {

class TexelIdCapture;

// The lighting layers inferred per object, in this order everywhere.
enum class InferredLayer { Diffuse, Specular };
inline constexpr size_t kInferredLayers = 2;
// How a texture is found: the solve and the two baselines it is compared with.
enum class InferenceMethod { LeastSquares, ForwardMapping, RaytracedTexture };
inline constexpr size_t kInferenceMethods = 3;

// How well each method's texture reproduces one object's segmented gold layer, summed over the
// samples that saw it; the report's PSNRs and counts come from these sums.
struct LayerFit {
  std::array<double, kInferenceMethods> squared_error = {};  // over every row and colour channel
  double values = 0;                                         // rows × 3
  double traced_values = 0;                                  // rows × 3 the ray-traced texture was measured over
  int64_t samples = 0;                                       // samples that gave rows
  int64_t renderings = 0;                                    // capture passes over those samples
  int64_t captured_pixels = 0;  // capture pixels (supersampled) that became rows, over those samples
  int64_t wide_pixels = 0;      // of them, captured outside their object's main pass set (CaptureStats)
  int64_t solves = 0;
  int64_t cg_iterations = 0;
  uint32_t texture_width = 0, texture_height = 0;

  void merge(const LayerFit& other);
};

struct InferenceSettings {
  gpu::FilterMode filter = gpu::FilterMode::Trilinear;
  int supersampling = 2;            // capture resolution / display resolution, per axis
  float coverage_threshold = 0.5f;  // pixels the gold coverage covers less are no constraint
  float tolerance = 1e-3f;          // CG's relative normal-equations residual, scaled per layer (layer_tolerance_scale)
  bool forward_mapping = true;      // measure the forward-mapping baseline
};

// One object's gold layers at one sample, at display resolution (engine/trace/gold_layers.h).
struct ObjectGold {
  const Image& coverage;
  const Image& diffuse;
  const Image& specular;
};

// What a group's solve gives one object: textures in `layout` column order, every MIP level.
struct ObjectTextures {
  size_t object = 0;
  TexelLayout layout;
  std::vector<size_t> samples;                   // the group's samples it covers pixels at, in order
  std::vector<glm::vec3> diffuse;                // one for all those samples
  std::vector<std::vector<glm::vec3>> specular;  // one per sample
  std::array<LayerFit, kInferredLayers> fit;
};

// Wall-clock seconds of the group's steps, for the report (the ray-traced baseline is the caller's).
struct InferenceSeconds {
  double capture = 0, solve = 0, baselines = 0;
};

struct GroupTextures {
  std::vector<ObjectTextures> objects;  // those observed at some sample, by index
  InferenceSeconds seconds;
};

class TextureInference {
 public:
  // `charts` per object of `cut_scene` (the scene with their branch cuts); none: not inferred in
  // this block. The display grid is width × height.
  TextureInference(gpu::Context& context, const Scene& cut_scene, std::vector<std::optional<Chart>> charts,
                   uint32_t width, uint32_t height, const InferenceSettings& settings);
  ~TextureInference();
  TextureInference(const TextureInference&) = delete;
  TextureInference& operator=(const TextureInference&) = delete;

  // Observes `object` (which must have a chart) at `sample`, `posed` being the cut scene as the
  // sample poses it. False when it covers no pixel enough there: it gets no texture at that sample.
  bool observe(size_t object, const Scene& posed, const Camera& camera, const ObjectGold& gold, size_t sample);

  // Per level-0 texel, the finest level the object's latest observation sees it through
  // (level0_finest_levels with the fill's margin): what a ray-traced texture for measure_traced
  // must hold, and how finely.
  std::vector<uint8_t> texel_levels_to_trace(size_t object) const;

  // Measures the ray-traced textures (level 0, alpha the fraction of the texel on the surface)
  // through the object's latest observation; off-surface texels and coarser levels are filled
  // as for forward mapping.
  void measure_traced(size_t object, const Image& diffuse, const Image& specular);

  // Solves the group observed since the last call and forgets it; warm starts carry over.
  GroupTextures solve_group();

 private:
  struct View;

  gpu::Context& context_;
  std::unique_ptr<TexelIdCapture> capture_;
  std::vector<std::optional<Chart>> charts_;
  uint32_t width_, height_;
  InferenceSettings settings_;
  std::vector<std::vector<View>> views_;  // per object, the group's observations
  std::vector<std::array<LayerFit, kInferredLayers>> fits_;
  std::array<std::vector<std::vector<glm::vec3>>, kInferredLayers> warm_;  // per layer and object
  InferenceSeconds seconds_;
};

}  // namespace rayfold
