#pragma once
// Texture inference by least squares (docs/design.md, "Least squares", thesis section 3.5): the
// texture x, every MIP level of it, that minimises ‖A·x − b‖² over the stacked views, plus the
// pyramidal term (eq. 3.9) and a range penalty keeping texels in [0,1] (our form of eq. 3.8),
// solved by conjugate gradients whose products run as compute shaders (or, when the Vulkan
// device is a CPU, as native code on the same cores).

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/gpu/context.h"
#include "engine/infer/regularized_system.h"
#include "engine/infer/rendering_matrix.h"

namespace rayfold {

enum class SolvePath {
  Auto,  // normal matrix when 2·rows > 4·texels (rows counting the pyramidal ones, thesis 3.5) and rows are short
  Cgls,  // products with A and Aᵀ each step
  NormalMatrix,  // one product with the CPU-built AᵀA each step
};

// Where the CG iteration runs.
enum class SolveDevice {
  Auto,    // Host when the Vulkan device is a CPU (lavapipe), else Vulkan
  Vulkan,  // compute shaders on the context's device (CglsSolver)
  Host,    // the host's cores (HostCglsSolver): same iteration, native code
};

struct SolveSettings {
  int max_iterations = 200;  // per range pass
  float tolerance = 1e-4f;   // per channel: ‖Aᵀ(b − Ax)‖ / ‖Aᵀb‖ of the regularized system, Jacobi-scaled
  float pyramid_weight = 0.01f;  // λ_p of eq. 3.9
  // Range: Σᵢ μᵢ·(max(0, xᵢ−1)² + max(0, −xᵢ)²) with μᵢ = range_weight·(AᵀA)ᵢᵢ of the
  // regularized system, so the pull to [0,1] is range_weight times the hold the data has on
  // each texel (a single N_rows/N_texels factor lets heavily seen coarse texels ignore it).
  // Quadratic on the texels out of range, so each pass solves a linear least-squares problem
  // (warm-started CG) with a diagonal penalty pulling the channels found out of range so far
  // to the bound they crossed, until a pass finds no new ones. The thesis's barrier (eq. 3.8)
  // would need a strictly feasible start and a nonlinear line search instead.
  bool range = true;
  float range_weight = 10.0f;
  // The top of the range: 1 for LDR content; linear HDR layers pass the largest value their
  // data holds, so the penalty stops overshoot without clipping highlights the gold image has.
  float range_max = 1.0f;
  int range_passes = 6;  // at most, including the unpenalized first one
  // A pass that still finds channels out of range only shows where the texture leaves it, so the
  // passes stop at this looser tolerance (or `tolerance`, if looser) until one finds nothing new;
  // the passes after it, and always the last, converge to `tolerance` (on the demo's floor: 113
  // iterations where a loose first pass alone took 154).
  float first_pass_tolerance = 5e-3f;
  // Both tolerances, per channel, are relative to ‖Aᵀb‖ of the layer's own rows times this
  // factor (≥ 1): layer_tolerance_scale for a layer of a sum, 1 for a texture on its own.
  glm::vec3 tolerance_scale{1.0f, 1.0f, 1.0f};
  SolvePath path = SolvePath::Auto;
  SolveDevice device = SolveDevice::Auto;
  // Largest storage binding a matrix chunk may use; 0 is the device's max_storage_range. Tests
  // shrink it to run the multi-chunk path. Vectors are not chunked: a texel or row vector of
  // vec4s must fit one binding (8M elements on lavapipe), else the solve throws a Device error.
  uint64_t matrix_chunk_bytes = 0;
};

struct SolveResult {
  std::vector<glm::vec3> texels;  // every level, in column order of the system (solve_textures: of the views' layout)
  int iterations = 0;             // CG iterations over all range passes
  int range_passes = 0;
  double relative_residual = 0.0;  // recomputed at the result, worst channel
  bool used_normal_matrix = false;
  bool on_host = false;  // the iteration ran on the host (SolveDevice::Host, or Auto on a CPU device)
};

// The tolerance scale of one layer of an image that is the sum of layers (diffuse + specular, as
// the player adds them), from Σ b² over the rows being fit of the image and of the layer, per
// channel: (‖image‖ / ‖layer‖)^½, at least 1. A layer holding a share s = ‖layer‖ / ‖image‖
// then stops at an error of about tolerance·‖image‖·√s, so the layers' squared errors split the
// image's budget (tolerance·‖image‖)² by their shares. Relative to itself alone, a dim layer
// was solved to a precision of its own size that the image cannot show: on the demo the walls'
// specular layer, under 2 % of the image, took 44 CG steps to reach 87 dB.
glm::vec3 layer_tolerance_scale(const glm::dvec3& image_squared, const glm::dvec3& layer_squared);

// Solves for the texture seen by all views at once (eq. 3.7: a diffuse layer stacks every
// viewpoint of a block); initial, when given, warm-starts it (e.g. a neighbouring sample).
SolveResult solve_textures(gpu::Context& context, std::span<const Observation> views, const SolveSettings& settings,
                           std::span<const glm::vec3> initial = {});
SolveResult solve_textures(gpu::Context& context, const RenderingMatrix& a, std::span<const glm::vec3> b,
                           const SolveSettings& settings, std::span<const glm::vec3> initial = {});

// The same on an already built system (tests compare it against a CPU solve of this system).
SolveResult solve_system(gpu::Context& context, const RegularizedSystem& system, const SolveSettings& settings,
                         std::span<const glm::vec3> initial = {});

}  // namespace rayfold
