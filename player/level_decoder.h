#pragma once
// Decoding of coded level images for the player (docs/design.md, "The player"): the sequential
// entropy decoding on CPU threads, everything after it on the GPU. A worker thread entropy-decodes
// an image and writes its quantized coefficients and quantizer steps straight into a host-visible
// staging buffer of its own; the frame then dequantizes + inverse-transforms them in a compute
// shader into a device buffer of RGB floats (the layout of codec::LevelImage). A wavelet image
// has no GPU half: its CPU decode is staged and copied as it is. Work for the next frame's
// missing images starts while the device still draws this one (prefetch), so decoding and
// staging overlap rendering.

#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <vector>

#include "engine/codec/rfpack.h"
#include "engine/core/thread_pool.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/pipeline.h"

namespace rayfold::player {

class LevelDecoder {
 public:
  LevelDecoder(gpu::Context& context, const codec::Rfpack& pack, unsigned threads);
  ~LevelDecoder();

  // Starts the CPU half of image `image` on the thread pool unless it is pending already.
  void prefetch(uint32_t image);
  // Drops pending work for images nobody will need (their results are discarded).
  void cancel_except(const std::vector<uint32_t>& keep);

  // Waits for the CPU half of every image in `images` (starting what was not prefetched);
  // returns the time spent waiting, in milliseconds. Releases the staging of the frame before.
  double finish_entropy(const std::vector<uint32_t>& images);
  // Records the GPU half of every image finish_entropy waited for, each into a new buffer of
  // width·height·3 floats (returned in the order of `images`). Their staging buffers stay alive
  // until the next finish_entropy.
  std::vector<gpu::Buffer> record_decode(const vk::raii::CommandBuffer& cmd, const std::vector<uint32_t>& images);

 private:
  // An image's GPU input, staged by a worker thread.
  struct Staged {
    gpu::Buffer upload;  // DCT: coefficients then the 3·64 steps (32-bit words); wavelet: RGB floats
    bool dct = false;
    uint32_t width = 0, height = 0, blocks_x = 0, blocks_y = 0;
    uint32_t steps_offset = 0;  // in words
  };
  Staged stage(uint32_t image) const;

  gpu::Context& context_;
  const codec::Rfpack& pack_;
  ThreadPool pool_;
  gpu::ComputePipeline inverse_dct_;
  std::map<uint32_t, std::shared_future<std::shared_ptr<Staged>>> pending_;
  std::map<uint32_t, std::shared_ptr<Staged>> staged_;  // this frame's
};

}  // namespace rayfold::player
