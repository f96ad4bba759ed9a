#include "player/level_decoder.h"

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstring>

#include "engine/codec/dct_codec.h"
#include "engine/codec/level_codec.h"
#include "engine/core/error.h"
#include "engine/core/timing.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::player {
namespace {

// Mirrors shaders/include/dct_inverse.glsl; the asserts state the offsets GLSL gives it.
struct InverseDctParams {
  uint32_t width, height, blocks_x;
  uint32_t coefficient_offset, steps_offset;  // in 32-bit words of the staging buffer
};
static_assert(sizeof(InverseDctParams) == 20);
static_assert(offsetof(InverseDctParams, width) == 0);
static_assert(offsetof(InverseDctParams, height) == 4);
static_assert(offsetof(InverseDctParams, blocks_x) == 8);
static_assert(offsetof(InverseDctParams, coefficient_offset) == 12);
static_assert(offsetof(InverseDctParams, steps_offset) == 16);
// One workgroup per block and one invocation per texel: the dispatch below counts blocks.
static_assert(glsl::dct_inverse::kBlockSize == 8, "dct_codec.h codes 8×8 blocks");

constexpr vk::BufferUsageFlags kStorage = vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth;

}  // namespace

LevelDecoder::LevelDecoder(gpu::Context& context, const codec::Rfpack& pack, unsigned threads)
    : context_(context),
      pack_(pack),
      pool_(threads),
      inverse_dct_(context, "dct_inverse.comp",
                   {vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer}, sizeof(InverseDctParams)) {
}

LevelDecoder::~LevelDecoder() { cancel_except({}); }

LevelDecoder::Staged LevelDecoder::stage(uint32_t image) const {
  const codec::ImageEntry& entry = pack_.info().images.at(image);
  const std::span<const uint8_t> body = pack_.image(image);
  auto staging = [&](size_t words) {
    return gpu::Buffer(context_, std::max<size_t>(words, 1) * 4,
                       vk::BufferUsageFlagBits::eStorageBuffer | vk::BufferUsageFlagBits::eTransferSrc,
                       gpu::MemoryUse::Upload);
  };
  Staged s;
  s.width = entry.width;
  s.height = entry.height;
  if (entry.codec == codec::LevelCodec::Dct && !body.empty()) {
    const codec::DctCoefficients k =
        codec::entropy_decode_dct(codec::level_stream_of_body(body, entry.codec, entry.width, entry.height));
    if (k.width != entry.width || k.height != entry.height)
      throw bad_input("level image {} decodes to {}x{}, the content says {}x{}", image, k.width, k.height, entry.width,
                      entry.height);
    s.dct = true;
    s.blocks_x = k.blocks_x;
    s.blocks_y = k.blocks_y;
    s.steps_offset = uint32_t(k.coefficients.size());
    s.upload = staging(k.coefficients.size() + k.steps.size());
    std::memcpy(s.upload.mapped(), k.coefficients.data(), k.coefficients.size() * 4);
    std::memcpy(s.upload.mapped() + k.coefficients.size() * 4, k.steps.data(), k.steps.size() * 4);
    return s;
  }
  // An empty stream is an image the allocation dropped: zero everywhere.
  const codec::LevelImage texels = body.empty()
                                       ? codec::LevelImage(entry.width, entry.height)
                                       : codec::decode_level_body(body, entry.codec, entry.width, entry.height);
  if (texels.width != entry.width || texels.height != entry.height)
    throw bad_input("level image {} decodes to {}x{}, the content says {}x{}", image, texels.width, texels.height,
                    entry.width, entry.height);
  s.upload = staging(texels.rgb.size());
  std::memcpy(s.upload.mapped(), texels.rgb.data(), texels.rgb.size() * 4);
  return s;
}

void LevelDecoder::prefetch(uint32_t image) {
  if (pending_.count(image)) return;
  auto task = std::make_shared<std::packaged_task<std::shared_ptr<Staged>()>>(
      [this, image] { return std::make_shared<Staged>(stage(image)); });
  pending_.emplace(image, task->get_future().share());
  pool_.submit([task] { (*task)(); });
}

void LevelDecoder::cancel_except(const std::vector<uint32_t>& keep) {
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (std::find(keep.begin(), keep.end(), it->first) == keep.end()) {
      it->second.wait();  // the task holds `this`; let it finish before forgetting it
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

double LevelDecoder::finish_entropy(const std::vector<uint32_t>& images) {
  const auto start = Clock::now();
  staged_.clear();
  for (uint32_t image : images) prefetch(image);
  for (uint32_t image : images) {
    auto it = pending_.find(image);
    staged_[image] = it->second.get();  // rethrows a decoding error
    pending_.erase(it);
  }
  return milliseconds_since(start);
}

std::vector<gpu::Buffer> LevelDecoder::record_decode(const vk::raii::CommandBuffer& cmd,
                                                     const std::vector<uint32_t>& images) {
  std::vector<gpu::Buffer> out;
  for (uint32_t image : images) {
    const Staged& s = *staged_.at(image);
    const size_t floats = size_t{s.width} * s.height * 3;
    gpu::Buffer decoded(context_, floats * sizeof(float), kStorage, gpu::MemoryUse::DeviceLocal);
    if (s.dct) {
      inverse_dct_.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, s.upload).storage_buffer(1, decoded));
      inverse_dct_.push_constants(cmd, InverseDctParams{s.width, s.height, s.blocks_x, 0, s.steps_offset});
      cmd.dispatch(s.blocks_x, s.blocks_y, 1);
    } else {
      cmd.copyBuffer(s.upload.handle(), decoded.handle(),
                     vk::BufferCopy{.srcOffset = 0, .dstOffset = 0, .size = floats * 4});
    }
    out.push_back(std::move(decoded));
  }
  return out;
}

}  // namespace rayfold::player
