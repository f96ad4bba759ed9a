#pragma once
// Ray tracing straight into the texture (docs/design.md, "Baselines"): the baseline that
// least-squares inference is compared against. Every texel of an object's texture is supersampled
// over its area in texture space, each subsample is mapped through the mesh's texture coordinates
// to the surface point it shows, and that point's outgoing radiance towards the eye is estimated
// with render_gold's own light transport, then box-decimated to one value per texel.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/image/image.h"
#include "engine/scene/scene.h"
#include "engine/trace/gold_renderer.h"

namespace rayfold {

class SurfaceTracer;

struct TextureTraceRequest {
  size_t object = 0;               // index into Scene::objects
  uint32_t width = 0, height = 0;  // level-0 texel grid of the texture
  // Normalized texture coordinates ([0,1]² covers the texture; values outside wrap around, i.e.
  // repeat addressing) of every vertex of the object's mesh (size == mesh.positions.size());
  // texel (x,y) covers [x/width,(x+1)/width]×[y/height,(y+1)/height], top row y=0 at coordinate 0.
  std::vector<glm::vec2> texture_coordinates;
  glm::vec3 eye{0.0f};         // world-space camera position: outgoing direction of each texel's radiance is towards it
  int samples_per_texel = 16;  // Sobol points over the texel's area, as a pixel's samples
  uint64_t seed = 0;
  unsigned threads = 0;  // trace_into_texture's: 0 all cores; the result is bit-identical for any count
  // Per texel (row-major, width×height), the finest MIP level the texture will be seen through
  // there: a texel seen only through level l takes samples_per_texel / 4^l subsamples (at least
  // one), so a texel of that level, the mean of 4^l, still averages samples_per_texel; 0xff: not
  // seen, not traced (it comes back as off the surface). Empty: every texel at level 0.
  std::vector<uint8_t> texel_levels;
};

struct TracedTexture {
  // width×height, RGB = mean radiance of the covered subsamples, alpha = fraction of the texel's
  // subsamples that landed on a triangle (0: texel not on the surface; then RGB = 0)
  Image diffuse;
  Image specular;  // same alpha
};

// The scene as posed now (Scene::world), ready to be traced into its objects' textures: the
// geometry, textures and lights are built once for every object traced at this pose. Settings
// supply max_bounces, roulette_after (width/height/spp/filter are ignored); threads == 0: all
// cores, and the result is bit-identical for any count.
class TextureTracer {
 public:
  TextureTracer(const Scene& scene, const GoldRenderSettings& settings, unsigned threads);
  ~TextureTracer();
  TextureTracer(const TextureTracer&) = delete;
  TextureTracer& operator=(const TextureTracer&) = delete;

  // Throws an internal Error for an invalid request (a texture-coordinate count other than the
  // vertex count, a zero size, an object out of range, non-finite coordinates).
  TracedTexture trace(const TextureTraceRequest& request) const;

 private:
  const Scene& scene_;
  std::unique_ptr<SurfaceTracer> tracer_;
};

// One texture at one pose, on request.threads threads.
TracedTexture trace_into_texture(const Scene& scene, const TextureTraceRequest& request,
                                 const GoldRenderSettings& settings);

}  // namespace rayfold
