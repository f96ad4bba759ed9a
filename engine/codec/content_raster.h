#pragma once
// The engine's reference raster of compiled content: every object drawn with its texture at a
// parameter sample — the block's chart (branch cut, affine map, addressing), the filter the
// textures were inferred for, MIP levels rebuilt from level 0 — at the space's supersampled
// resolution and filtered to display pixels with the shared pixel filter, as the gold frames
// were. What the encode stage measures its PSNR with, and what the player is tested against.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "engine/codec/content.h"
#include "engine/codec/level_image.h"
#include "engine/codec/texture_decoder.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/gpu_image.h"
#include "engine/image/image.h"
#include "engine/scene/impostor.h"
#include "engine/scene/parameter_space.h"
#include "engine/scene/scene.h"

namespace rayfold::gpu {
class ObjectRaster;
}

namespace rayfold::codec {

// A reflector's environment maps at one sample, linear cube chains as cube_atlas.h's
// cube_levels gives them (level l: s_l × 6·s_l, faces stacked), each with its impostor.
struct ObjectReflection {
  std::vector<Image> local;  // empty: no local map
  std::vector<Image> distant;
  Impostor local_impostor, distant_impostor;
  bool split_hull = false;  // hull triangles read the distant map alone
};

// An object's texture at one sample: its block's chart and the linear level-0 texels (the sum
// of the lighting layers), or the full MIP chain as inference wrote it; for a reflector played
// through its maps, the diffuse layer alone and the maps.
struct ObjectTexture {
  const BlockChart* chart = nullptr;
  size_t block = 0;                // identifies the chart for caching the cut geometry
  LevelImage level0;               // used when `levels` is empty: MIPs rebuilt by decimation
  std::vector<LevelImage> levels;  // optional full chain, level 0 first
  std::optional<ObjectReflection> reflection;
};

// Every object's texture at `sample` as the CPU reference decoder gives it (the sum of its
// lighting layers; a reflector with maps its diffuse layer and the maps): what a player must show.
std::vector<std::optional<ObjectTexture>> decode_textures(TextureDecoder& decoder, const ContentInfo& info,
                                                          std::span<const uint32_t> sample);

// A reflector's maps at `sample` decoded by the CPU reference decoder; none where it has none.
std::optional<ObjectReflection> decode_reflection(TextureDecoder& decoder, const ContentInfo& info, uint32_t object,
                                                  std::span<const uint32_t> sample);

// The impostor a map's block stores, as the scene library has it.
Impostor to_impostor(const MapImpostor& stored);
MapImpostor to_map_impostor(const Impostor& impostor);

class ContentRaster {
 public:
  ContentRaster(gpu::Context& context, const Scene& scene, const ParameterSpace& space, gpu::FilterMode filter);
  ~ContentRaster();

  // The linear display-resolution frame of `sample` (objects without a texture stay black).
  Image render(size_t sample, const std::vector<std::optional<ObjectTexture>>& textures);
  // The same with the scene posed by `pose` instead of a sample's parameters: a viewpoint
  // between or off the samples (benchmarks against fresh gold renders there).
  Image render_posed(const std::function<void(Scene&)>& pose,
                     const std::vector<std::optional<ObjectTexture>>& textures);

 private:
  // The scene with each object's branch cut for its block, and the object raster built on it.
  using CutGeometry = std::pair<Scene, std::unique_ptr<gpu::ObjectRaster>>;
  CutGeometry& geometry_for(const std::vector<std::optional<ObjectTexture>>& textures);
  Image render_reflector(gpu::ObjectRaster& raster, const Scene& posed, const glm::mat4& clip_from_world, size_t object,
                         const ObjectTexture& texture, const gpu::GpuImage& diffuse, const vk::raii::Sampler& sampler,
                         uint32_t width, uint32_t height);

  gpu::Context& context_;
  const Scene& scene_;
  const ParameterSpace& space_;
  gpu::FilterMode filter_;
  // Rasters by the blocks whose branch cuts their geometry carries (one per object).
  std::map<std::vector<size_t>, CutGeometry> rasters_;
  // Made when the first reflector is drawn: Schlick's table, and per object its hull flags.
  std::unique_ptr<gpu::GpuImage> schlick_;
  std::map<size_t, gpu::Buffer> hull_flags_;
};

// 8-bit display frames, as video codecs and viewers see them: x^(1/γ), clamped, rounded; RGB.
std::vector<uint8_t> display_bytes(const Image& linear, float gamma);
// PSNR (peak 255) between two 8-bit frames of one size.
double psnr_8bit(std::span<const uint8_t> a, std::span<const uint8_t> b);

}  // namespace rayfold::codec
