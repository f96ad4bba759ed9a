#pragma once
// Environment-map inference of one reflector at one parameter sample (docs/design.md,
// "Environment maps"; thesis chapter 5): the cube maps whose environment-mapped renders best
// reproduce the reflector's incident light in the gold layers (docs/layers.md, version 2). Each
// layer is captured (environment_capture.h) at the supersampled resolution through its own
// impostor, filtered to display pixels like a texture's matrix, and solved by the same least
// squares with the seam-aware pyramidal term: the local layer (RGB premultiplied, and its
// coverage A, a second solve of one channel) through the reflector's least ellipsoid, the
// distant one through a box around the scene. The player then draws
// specular = F·(local + (1 − A)·distant), whose error against the gold specular layer is the
// maps' fidelity.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/gpu/context.h"
#include "engine/image/image.h"
#include "engine/infer/rendering_matrix.h"
#include "engine/scene/impostor.h"
#include "engine/scene/scene.h"

namespace rayfold {

class EnvironmentCapture;
class TriangleIdRaster;

// A reflector's impostors (thesis 5.4 and 5.7), both with its area-weighted centroid as the
// maps' origin: the local layer's least axis-aligned ellipsoid about that centroid holding the
// reflector and its `near` objects (whose reflections the local layer holds too, so they move
// with the right parallax), and the distant layer's axis-aligned box of the whole scene.
struct ReflectorImpostors {
  Impostor local;
  Impostor distant;
};
ReflectorImpostors fit_reflector_impostors(const Scene& posed, size_t object, std::span<const int> near = {});

struct EnvironmentInferenceSettings {
  int supersampling = 2;            // capture resolution / display resolution, per axis
  float coverage_threshold = 0.5f;  // pixels the gold coverage covers less are no constraint
  float tolerance = 1e-3f;          // CG's relative normal-equations residual
  float lod_bias = 0.0f;            // added to the sampler's level of detail in capture and playback
  // λ_p of the pyramidal term (least_squares.h): how strongly each MIP level is held to the
  // average of the level below. Maps have more texels than rows, so this decides how much of the
  // gold layers' noise they fit, and so how they read from viewpoints between the samples: at
  // the textures' 0.01 the vase's maps fit their own view and fall 10 dB off the path; 10 is the
  // best of 0.01, 1, 10 and 100 there (docs/benchmarks.md).
  float pyramid_weight = 10.0f;
  uint32_t local_face_size = 32;    // powers of two
  uint32_t distant_face_size = 64;
};

// One reflector's gold layers at one sample, at display resolution (gold_layers.h), premultiplied
// by coverage. `local` is empty where the split is unavailable: all incident light is distant.
struct ReflectorGold {
  const Image& coverage;
  const Image& specular;
  const Image& fresnel;
  const Image& local;
  const Image& distant;
};

// Squared errors over rows × 3 colour channels, summed over samples.
struct MapFit {
  double squared_error = 0.0, values = 0.0;
  void add(const MapFit& o) { squared_error += o.squared_error, values += o.values; }
};

struct ReflectorMaps {
  TexelLayout local_layout, distant_layout;  // cube chains; local_layout empty without a local layer
  std::vector<glm::vec4> local;              // premultiplied RGB and coverage A, every level
  std::vector<glm::vec3> distant;
  uint32_t rows = 0;              // display pixels that constrained the maps
  uint32_t local_rows = 0;        // of them, those off the hull, which constrained the local map
  MapFit local_fit, distant_fit;  // each map against its own segmented layer
  MapFit specular_fit;            // F·(local + (1 − A)·distant) against the gold specular layer
  uint32_t renderings = 0;        // capture passes
  int cg_iterations = 0;
  double capture_seconds = 0.0, solve_seconds = 0.0;
};

class EnvironmentInference {
 public:
  // `scene` is the scene the captures draw (posed per sample by the caller); width × height the
  // display grid of the gold layers.
  EnvironmentInference(gpu::Context& context, const Scene& scene, uint32_t width, uint32_t height,
                       const EnvironmentInferenceSettings& settings);
  ~EnvironmentInference();
  EnvironmentInference(const EnvironmentInference&) = delete;
  EnvironmentInference& operator=(const EnvironmentInference&) = delete;

  // The maps of `object` at the sample `posed` is posed as; nothing where the gold coverage
  // lets no pixel constrain them. `warm`, if given, starts the solves (the previous sample's).
  // With `split_hull` (a local layer of the reflector alone: no near objects), pixels showing a
  // triangle of its convex hull (convex_hull_triangles) see no local light, so they constrain the
  // distant map only and are drawn from it alone; a display pixel counts as such when any of its
  // supersampled pixels shows one.
  std::optional<ReflectorMaps> infer(size_t object, const Scene& posed, const Camera& camera, const ReflectorGold& gold,
                                     const ReflectorImpostors& impostors, bool split_hull,
                                     const ReflectorMaps* warm = nullptr);

 private:
  gpu::Context& context_;
  std::unique_ptr<EnvironmentCapture> capture_;
  std::unique_ptr<TriangleIdRaster> triangle_ids_;
  uint32_t width_, height_;
  EnvironmentInferenceSettings settings_;
};

}  // namespace rayfold
