#pragma once
// Internal to engine/trace: the gold renderer's light transport entered at a surface point, which
// trace_into_texture (texture_tracer.h) runs for every texel subsample.

#include <functional>
#include <memory>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/scene/scene.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/sampling.h"

namespace rayfold {

// One estimate of the radiance leaving a surface point, by layer as render_gold splits it.
struct SurfaceRadiance {
  glm::vec3 diffuse{0.0f};
  glm::vec3 specular{0.0f};
};

// render_gold's path tracer entered at a point on a triangle instead of through a camera ray,
// with the Embree geometry, textures and lights of the posed scene it needs. It is defined in
// gold_renderer.cpp beside render_gold so the two run the same code.
class SurfaceTracer {
 public:
  // Only max_bounces and roulette_after of `settings` matter; threads == 0: all cores.
  SurfaceTracer(const Scene& scene, const GoldRenderSettings& settings, unsigned threads);
  ~SurfaceTracer();
  SurfaceTracer(const SurfaceTracer&) = delete;
  SurfaceTracer& operator=(const SurfaceTracer&) = delete;

  // Calls body(i) for i in [0, count) on the tracer's threads, in the floating-point mode
  // render_gold's workers use (so results match it and do not depend on the schedule).
  void parallel_for(size_t count, const std::function<void(size_t)>& body);

  // The radiance leaving triangle `triangle` of `object` at Embree barycentrics (b1, b2)
  // towards `eye`, as render_gold estimates it at a camera ray's first hit there, with the
  // numbers of `u` past the position its first() gives (the camera's film position there, the
  // texture tracer's point in the texel here). Non-finite estimates come back as 0, as
  // render_gold drops them.
  SurfaceRadiance radiance(int object, int triangle, glm::vec2 barycentrics, glm::vec3 eye, PathSample& u) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace rayfold
