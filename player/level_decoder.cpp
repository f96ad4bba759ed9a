#include "player/level_decoder.h"

#include <chrono>
#include <cstring>

#include "engine/codec/level_codec.h"
#include "engine/core/error.h"

namespace rayfold::player {
namespace {

struct InverseDctParams {
  uint32_t width, height, blocks_x;
  uint32_t coefficient_offset, steps_offset;  // in 32-bit words of the upload buffer
};

constexpr vk::BufferUsageFlags kStorage = vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth;

}  // namespace

LevelDecoder::LevelDecoder(gpu::Context& context, const codec::Rfpack& pack, unsigned threads)
    : context_(context),
      pack_(pack),
      pool_(threads),
      inverse_dct_(context, "dct_inverse.comp", {vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
                   sizeof(InverseDctParams)) {}

LevelDecoder::CpuHalf LevelDecoder::decode_cpu(uint32_t image) const {
  const codec::ImageEntry& entry = pack_.info().images.at(image);
  const std::span<const uint8_t> body = pack_.image(image);
  // An empty stream is an image the allocation dropped: zero everywhere.
  if (body.empty()) return codec::LevelImage(entry.width, entry.height);
  CpuHalf half;
  if (entry.codec == codec::LevelCodec::Dct)
    half = codec::entropy_decode_dct(codec::level_stream_of_body(body, entry.codec, entry.width, entry.height));
  else
    half = codec::decode_level_body(body, entry.codec, entry.width, entry.height);
  const auto [w, h] = std::visit([](const auto& v) { return std::pair(v.width, v.height); }, half);
  if (w != entry.width || h != entry.height)
    throw bad_input("level image {} decodes to {}x{}, the content says {}x{}", image, w, h, entry.width, entry.height);
  return half;
}

void LevelDecoder::prefetch(uint32_t image) {
  if (pending_.count(image) || staged_.count(image)) return;
  auto task = std::make_shared<std::packaged_task<std::shared_ptr<CpuHalf>()>>(
      [this, image] { return std::make_shared<CpuHalf>(decode_cpu(image)); });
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
  const auto start = std::chrono::steady_clock::now();
  staged_.clear();
  for (uint32_t image : images) prefetch(image);
  for (uint32_t image : images) {
    auto it = pending_.find(image);
    staged_[image] = it->second.get();  // rethrows a decoding error
    pending_.erase(it);
  }
  // One host-visible buffer for every image's GPU input: coefficients and steps, or texels.
  size_t words = 0;
  for (const auto& [image, half] : staged_) {
    if (const auto* k = std::get_if<codec::DctCoefficients>(half.get())) words += k->coefficients.size() + k->steps.size();
    else words += std::get<codec::LevelImage>(*half).rgb.size();
  }
  if (words > 0 && (upload_.size() < words * 4 || upload_.size() > 4 * words * 4))
    upload_ = gpu::Buffer(context_, words * 4, vk::BufferUsageFlagBits::eStorageBuffer | vk::BufferUsageFlagBits::eTransferSrc,
                          gpu::MemoryUse::Upload);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

std::vector<gpu::Buffer> LevelDecoder::record_decode(const vk::raii::CommandBuffer& cmd, const std::vector<uint32_t>& images) {
  std::vector<gpu::Buffer> out;
  size_t word = 0;
  auto* words = reinterpret_cast<uint32_t*>(upload_.mapped());
  for (uint32_t image : images) {
    const codec::ImageEntry& entry = pack_.info().images.at(image);
    const size_t floats = size_t{entry.width} * entry.height * 3;
    gpu::Buffer decoded(context_, floats * sizeof(float), kStorage, gpu::MemoryUse::DeviceLocal);
    const CpuHalf& half = *staged_.at(image);
    if (const auto* k = std::get_if<codec::DctCoefficients>(&half)) {
      const InverseDctParams params{k->width, k->height, k->blocks_x, uint32_t(word), uint32_t(word + k->coefficients.size())};
      std::memcpy(words + word, k->coefficients.data(), k->coefficients.size() * 4);
      std::memcpy(words + word + k->coefficients.size(), k->steps.data(), k->steps.size() * 4);
      word += k->coefficients.size() + k->steps.size();
      inverse_dct_.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, upload_).storage_buffer(1, decoded));
      inverse_dct_.push_constants(cmd, params);
      cmd.dispatch(k->blocks_x, k->blocks_y, 1);
    } else {
      const codec::LevelImage& texels = std::get<codec::LevelImage>(half);
      std::memcpy(words + word, texels.rgb.data(), texels.rgb.size() * 4);
      cmd.copyBuffer(upload_.handle(), decoded.handle(), vk::BufferCopy{.srcOffset = word * 4, .dstOffset = 0, .size = texels.rgb.size() * 4});
      word += texels.rgb.size();
    }
    out.push_back(std::move(decoded));
  }
  return out;
}

size_t LevelDecoder::decoded_bytes(uint32_t image) const {
  const codec::ImageEntry& entry = pack_.info().images.at(image);
  return size_t{entry.width} * entry.height * 3 * sizeof(float);
}

}  // namespace rayfold::player
