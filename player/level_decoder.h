#pragma once
// Decoding of coded level images for the player (DESIGN.md section 11): the sequential entropy
// decoding on CPU threads, everything after it on the GPU. A DCT image's quantized coefficients
// are uploaded and dequantized + inverse-transformed by a compute shader into a device buffer of
// RGB floats (the layout of codec::LevelImage); a wavelet image has no GPU half, so its CPU
// decode is uploaded as it is. Entropy decoding of an image can start early (prefetch), while
// the GPU still works on the frame before.

#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <variant>
#include <vector>

#include "engine/codec/dct_codec.h"
#include "engine/codec/level_image.h"
#include "engine/codec/rfpack.h"
#include "engine/core/thread_pool.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/pipeline.h"

namespace rayfold::player {

class LevelDecoder {
 public:
  LevelDecoder(gpu::Context& context, const codec::Rfpack& pack, unsigned threads);

  // Starts the CPU half of image `image` on the thread pool unless it is pending already.
  void prefetch(uint32_t image);
  bool pending(uint32_t image) const { return pending_.count(image) != 0; }
  // Drops pending work for images nobody will need (their results are discarded).
  void cancel_except(const std::vector<uint32_t>& keep);

  // Waits for the CPU half of every image in `images` (starting what was not prefetched) and
  // stages their GPU inputs; returns the time spent waiting, in milliseconds.
  double finish_entropy(const std::vector<uint32_t>& images);
  // Records the GPU half of every image finish_entropy staged, each into a new buffer of
  // width·height·3 floats (returned in the order of `images`). The staging memory stays alive
  // until the next finish_entropy.
  std::vector<gpu::Buffer> record_decode(const vk::raii::CommandBuffer& cmd, const std::vector<uint32_t>& images);

  // Bytes of the decoded image `image` on the device.
  size_t decoded_bytes(uint32_t image) const;

 private:
  using CpuHalf = std::variant<codec::DctCoefficients, codec::LevelImage>;
  CpuHalf decode_cpu(uint32_t image) const;

  gpu::Context& context_;
  const codec::Rfpack& pack_;
  ThreadPool pool_;
  gpu::ComputePipeline inverse_dct_;
  std::map<uint32_t, std::shared_future<std::shared_ptr<CpuHalf>>> pending_;
  // The staged CPU halves of the images being decoded this frame, and their upload buffer.
  std::map<uint32_t, std::shared_ptr<CpuHalf>> staged_;
  gpu::Buffer upload_;
};

}  // namespace rayfold::player
