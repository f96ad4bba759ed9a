#pragma once
// Ray tracing straight into the texture (DESIGN.md section 7): the baseline that least-squares
// inference is compared against. Every texel of an object's texture is supersampled over its
// area in texture space, each subsample is mapped through the mesh's texture coordinates to the
// surface point it shows, and that point's outgoing radiance towards the eye is estimated with
// render_gold's own light transport, then box-decimated to one value per texel.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/image/image.h"
#include "engine/scene/scene.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/sampling.h"

namespace rayfold {

struct TextureTraceRequest {
  size_t object = 0;               // index into Scene::objects
  uint32_t width = 0, height = 0;  // level-0 texel grid of the texture
  // Normalized texture coordinates ([0,1]² covers the texture; values outside wrap around, i.e.
  // repeat addressing) of every vertex of the object's mesh (size == mesh.positions.size());
  // texel (x,y) covers [x/width,(x+1)/width]×[y/height,(y+1)/height], top row y=0 at coordinate 0.
  std::vector<glm::vec2> texture_coordinates;
  glm::vec3 eye{0.0f};         // world-space camera position: outgoing direction of each texel's radiance is towards it
  int samples_per_texel = 16;  // rounded up to a square, stratified over the texel's area
  uint64_t seed = 0;
  unsigned threads = 0;  // 0: all cores; result must be bit-identical for any thread count
};

struct TracedTexture {
  // width×height, RGB = mean radiance of the covered subsamples, alpha = fraction of the texel's
  // subsamples that landed on a triangle (0: texel not on the surface; then RGB = 0)
  Image diffuse;
  Image specular;  // same alpha
};

// The scene as posed now (Scene::world). Settings supply max_bounces, roulette_after
// (width/height/spp/filter are ignored). Throws an internal Error for an invalid request (a
// texture-coordinate count other than the vertex count, a zero size, an object out of range,
// non-finite coordinates).
TracedTexture trace_into_texture(const Scene& scene, const TextureTraceRequest& request,
                                 const GoldRenderSettings& settings);

namespace detail {

// One estimate of the radiance leaving a surface point, by layer as render_gold splits it.
struct SurfaceRadiance {
  glm::vec3 diffuse{0.0f};
  glm::vec3 specular{0.0f};
};

// render_gold's path tracer entered at a point on a triangle instead of through a camera ray,
// with the Embree geometry, textures and lights of the posed scene it needs. It is defined in
// gold_renderer.cpp beside render_gold so the two run the same code; not for use outside
// engine/trace.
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
  // towards `eye`, as render_gold estimates it at a camera ray's first hit there: u_light and
  // u_bsdf are that vertex's stratified light and BSDF samples, `rng` supplies the rest.
  // Non-finite estimates come back as 0, as render_gold drops them.
  SurfaceRadiance radiance(int object, int triangle, glm::vec2 barycentrics, glm::vec3 eye, Rng& rng,
                           glm::vec2 u_light, glm::vec2 u_bsdf) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace detail
}  // namespace rayfold
