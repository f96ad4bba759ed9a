#pragma once
// The player (docs/design.md, "The player"; thesis 4.7): per frame, the nearest parameter sample
// (or the samples around the point with --blend); each object's level images fetched through the
// LevelCache, the missing ones entropy-decoded on CPU threads and dequantized + inverse-DCT'd
// on the GPU; the pyramid levels added on the GPU, raised from the coded gamma domain to linear,
// the lighting layers summed, the MIP chain rebuilt; then every object drawn with its block's
// chart and the compiled filter mode at the space's supersampling, filtered to display pixels
// and gamma-corrected. The result is an RGBA8 image the window blits and headless mode saves.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "engine/gpu/context.h"
#include "engine/gpu/gpu_image.h"
#include "engine/image/image.h"
#include "player/level_cache.h"
#include "player/playback_content.h"
#include "player/trajectory.h"

namespace rayfold::player {

struct PlayerSettings {
  uint32_t width = 0, height = 0;  // display size; 0: the content's frame size
  int supersampling = 0;  // raster samples per display pixel and axis; 0: the space's (as the reference raster)
  bool blend = false;     // multilinear blend of the samples around the point
  CacheSettings cache;
  unsigned decode_threads = 0;  // entropy-decoding threads; 0: one per core
};

// Milliseconds of one frame by stage. CPU stages are wall time on the calling thread; GPU stages
// come from timestamp queries around each stage's commands.
struct FrameStats {
  double total_ms = 0;           // wall time of render()
  double entropy_decode_ms = 0;  // waiting for CPU entropy decoding (what prefetching did not hide)
  double gpu_decode_ms = 0;      // coefficient upload, dequantization + inverse DCT
  double additions_ms = 0;       // level additions, inverse gamma, layer sum, MIP rebuild, texture copies
  double draw_ms = 0;            // depth pre-pass, object draws, display filter, gamma
  uint32_t images_decoded = 0;   // level images decoded this frame (cache misses)
  uint32_t images_reused = 0;    // level images found in the cache
  size_t sample = 0;             // the nearest sample's linear index
};

class Player {
 public:
  Player(gpu::Context& context, const PlaybackContent& content, const PlayerSettings& settings = {});
  ~Player();
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  // Renders the frame at `point` into display_image(). With `next`, entropy decoding of the
  // images the next frame will miss starts while this frame's GPU work runs.
  FrameStats render(const ParameterPoint& point, const ParameterPoint* next = nullptr);

  // Decodes every texture the points need and keeps them, so that render() of these points only
  // draws: the "pre-decoded" baseline of the benchmark.
  void predecode(const std::vector<ParameterPoint>& points);

  // Changes the display size (the window's framebuffer); the next render() uses it.
  void resize(uint32_t width, uint32_t height);
  uint32_t width() const;
  uint32_t height() const;

  // The last frame: RGBA8 UNORM holding gamma-encoded values, usage sampled | transfer source,
  // left in eTransferSrcOptimal after render().
  gpu::GpuImage& display_image();
  // The last frame read back: 8-bit RGB rows (as PNGs store them), and linear RGBA floats.
  std::vector<uint8_t> read_rgb8();
  Image read_linear();

  const LevelCache& cache() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rayfold::player
