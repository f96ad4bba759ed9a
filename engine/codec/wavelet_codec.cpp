// The wavelet level codec: OpenJPEG over in-memory streams (wavelet_codec.h).

#include "engine/codec/wavelet_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include <openjpeg.h>

#include "engine/codec/level_codec.h"
#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rayfold::codec {
namespace {

constexpr uint8_t kVersion = 1;
constexpr int kPrecision = 16;
constexpr double kMaxScale = 1048576.0;  // 2^20: tiny images do not get absurd scales

// OpenJPEG's messages go to our log at debug level; the last error is kept for the exception.
struct Messages {
  std::string last_error;
};
void on_info(const char* message, void*) { log::debug("openjpeg: {}", std::string_view(message)); }
void on_warning(const char* message, void*) { log::debug("openjpeg warning: {}", std::string_view(message)); }
void on_error(const char* message, void* data) {
  std::string_view text(message);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
  log::debug("openjpeg error: {}", text);
  static_cast<Messages*>(data)->last_error = std::string(text);
}

struct CodecDeleter {
  void operator()(opj_codec_t* c) const { opj_destroy_codec(c); }
};
struct StreamDeleter {
  void operator()(opj_stream_t* s) const { opj_stream_destroy(s); }
};
struct ImageDeleter {
  void operator()(opj_image_t* i) const { opj_image_destroy(i); }
};
using CodecPtr = std::unique_ptr<opj_codec_t, CodecDeleter>;
using StreamPtr = std::unique_ptr<opj_stream_t, StreamDeleter>;
using ImagePtr = std::unique_ptr<opj_image_t, ImageDeleter>;

void set_handlers(opj_codec_t* codec, Messages& messages) {
  opj_set_info_handler(codec, on_info, &messages);
  opj_set_warning_handler(codec, on_warning, &messages);
  opj_set_error_handler(codec, on_error, &messages);
}

// A growable byte buffer OpenJPEG writes into (it may seek back to patch lengths).
struct WriteBuffer {
  std::vector<uint8_t> data;
  size_t position = 0;
};
OPJ_SIZE_T write_bytes(void* source, OPJ_SIZE_T count, void* user) {
  auto& b = *static_cast<WriteBuffer*>(user);
  if (b.position + count > b.data.size()) b.data.resize(b.position + count);
  std::memcpy(b.data.data() + b.position, source, count);
  b.position += count;
  return count;
}
OPJ_OFF_T skip_write(OPJ_OFF_T count, void* user) {
  auto& b = *static_cast<WriteBuffer*>(user);
  if (count < 0 && OPJ_OFF_T(b.position) + count < 0) return -1;
  b.position = size_t(OPJ_OFF_T(b.position) + count);
  if (b.position > b.data.size()) b.data.resize(b.position);
  return count;
}
OPJ_BOOL seek_write(OPJ_OFF_T position, void* user) {
  auto& b = *static_cast<WriteBuffer*>(user);
  if (position < 0) return OPJ_FALSE;
  b.position = size_t(position);
  if (b.position > b.data.size()) b.data.resize(b.position);
  return OPJ_TRUE;
}

// A read-only view OpenJPEG reads from; never past its end.
struct ReadBuffer {
  std::span<const uint8_t> data;
  size_t position = 0;
};
OPJ_SIZE_T read_bytes(void* destination, OPJ_SIZE_T count, void* user) {
  auto& b = *static_cast<ReadBuffer*>(user);
  const size_t left = b.data.size() - b.position;
  if (left == 0) return OPJ_SIZE_T(-1);  // OpenJPEG's end of stream
  const size_t n = std::min<size_t>(count, left);
  std::memcpy(destination, b.data.data() + b.position, n);
  b.position += n;
  return n;
}
OPJ_OFF_T skip_read(OPJ_OFF_T count, void* user) {
  auto& b = *static_cast<ReadBuffer*>(user);
  const OPJ_OFF_T target = std::clamp<OPJ_OFF_T>(OPJ_OFF_T(b.position) + count, 0, OPJ_OFF_T(b.data.size()));
  const OPJ_OFF_T moved = target - OPJ_OFF_T(b.position);
  b.position = size_t(target);
  return moved;
}
OPJ_BOOL seek_read(OPJ_OFF_T position, void* user) {
  auto& b = *static_cast<ReadBuffer*>(user);
  if (position < 0 || uint64_t(position) > b.data.size()) return OPJ_FALSE;
  b.position = size_t(position);
  return OPJ_TRUE;
}

int resolutions_for(uint32_t width, uint32_t height) {
  const uint32_t side = std::min(width, height);
  int levels = 1;
  while (levels < 6 && (side >> levels) >= 1) ++levels;  // ⌊log₂ side⌋ + 1, at most 6
  return levels;
}

}  // namespace

double wavelet_target_psnr(double quality) { return 3.01 * std::clamp(quality, kMinQuality, kMaxQuality) - 13.3; }

std::vector<uint8_t> encode_wavelet(const LevelImage& image, double quality) {
  if (image.width == 0 || image.height == 0)
    throw bad_input("cannot code an empty {}x{} level image", image.width, image.height);
  if (image.width > kMaxLevelSide || image.height > kMaxLevelSide)
    throw bad_input("level image {}x{} exceeds the largest side {}", image.width, image.height, kMaxLevelSide);
  if (image.rgb.size() != image.texels() * 3)
    throw bad_input("level image {}x{} has {} values, expected {}", image.width, image.height, image.rgb.size(),
                    image.texels() * 3);
  float peak = 0.0f;
  for (float v : image.rgb) {
    if (!std::isfinite(v)) throw bad_input("level image has a non-finite value");
    peak = std::max(peak, std::fabs(v));
  }
  const double scale = peak > 0.0f ? std::min(kMaxScale, 32767.0 / double(peak)) : 1.0;
  const auto scale_f = float(scale);

  opj_image_cmptparm_t parameters[3];
  std::memset(parameters, 0, sizeof(parameters));
  for (auto& p : parameters) {
    p.dx = p.dy = 1;
    p.w = image.width;
    p.h = image.height;
    p.prec = kPrecision;
    p.sgnd = 1;
  }
  ImagePtr j2k_image(opj_image_create(3, parameters, OPJ_CLRSPC_SRGB));
  if (!j2k_image) throw internal_error("OpenJPEG could not create a {}x{} image", image.width, image.height);
  j2k_image->x0 = j2k_image->y0 = 0;
  j2k_image->x1 = image.width;
  j2k_image->y1 = image.height;
  const size_t texels = image.texels();
  for (int c = 0; c < 3; ++c) {
    OPJ_INT32* data = j2k_image->comps[c].data;
    for (size_t i = 0; i < texels; ++i) {
      const double v = std::round(double(image.rgb[i * 3 + c]) * scale_f);
      data[i] = OPJ_INT32(std::clamp(v, -32768.0, 32767.0));
    }
  }

  opj_cparameters_t cp;
  opj_set_default_encoder_parameters(&cp);
  cp.tcp_numlayers = 1;
  cp.cp_fixed_quality = 1;
  const double target = wavelet_target_psnr(quality) + 20.0 * std::log10(65535.0 / double(scale_f));
  cp.tcp_distoratio[0] = float(std::max(1.0, target));
  cp.irreversible = 1;
  cp.tcp_mct = 1;
  cp.numresolution = resolutions_for(image.width, image.height);
  cp.cblockw_init = cp.cblockh_init = 64;
  cp.cod_format = 0;  // J2K codestream

  Messages messages;
  CodecPtr codec(opj_create_compress(OPJ_CODEC_J2K));
  if (!codec) throw internal_error("OpenJPEG could not create an encoder");
  set_handlers(codec.get(), messages);
  if (!opj_setup_encoder(codec.get(), &cp, j2k_image.get()))
    throw internal_error("OpenJPEG rejected the encoder set-up for {}x{}: {}", image.width, image.height,
                         messages.last_error);
  WriteBuffer buffer;
  StreamPtr stream(opj_stream_create(1 << 16, OPJ_FALSE));
  if (!stream) throw internal_error("OpenJPEG could not create an output stream");
  opj_stream_set_user_data(stream.get(), &buffer, nullptr);
  opj_stream_set_write_function(stream.get(), write_bytes);
  opj_stream_set_skip_function(stream.get(), skip_write);
  opj_stream_set_seek_function(stream.get(), seek_write);
  if (!opj_start_compress(codec.get(), j2k_image.get(), stream.get()) || !opj_encode(codec.get(), stream.get()) ||
      !opj_end_compress(codec.get(), stream.get()))
    throw internal_error("OpenJPEG failed to encode a {}x{} level image: {}", image.width, image.height,
                         messages.last_error);
  stream.reset();  // flushes

  std::vector<uint8_t> out;
  write_level_header(out,
                     {.codec = LevelCodec::Wavelet, .version = kVersion, .width = image.width, .height = image.height});
  write_f32(out, scale_f);
  out.insert(out.end(), buffer.data.begin(), buffer.data.end());
  return out;
}

LevelImage decode_wavelet(std::span<const uint8_t> stream) {
  LevelHeader header;
  size_t offset = read_level_header(stream, header);
  if (header.codec != LevelCodec::Wavelet) throw bad_input("not a wavelet level stream (codec {})", int(header.codec));
  if (header.version != kVersion) throw bad_input("wavelet level stream version {} is not supported", header.version);
  const float scale = read_f32(stream, offset);
  if (!std::isfinite(scale) || scale <= 0.0f || scale > float(kMaxScale))
    throw bad_input("wavelet level stream has an invalid scale {}", scale);
  ReadBuffer buffer{stream.subspan(offset), 0};
  if (buffer.data.size() < 2) throw bad_input("wavelet level stream is truncated");

  Messages messages;
  CodecPtr codec(opj_create_decompress(OPJ_CODEC_J2K));
  if (!codec) throw internal_error("OpenJPEG could not create a decoder");
  set_handlers(codec.get(), messages);
  opj_dparameters_t dp;
  opj_set_default_decoder_parameters(&dp);
  if (!opj_setup_decoder(codec.get(), &dp)) throw internal_error("OpenJPEG rejected the decoder set-up");
  opj_decoder_set_strict_mode(codec.get(), OPJ_TRUE);  // a truncated codestream is an error
  StreamPtr input(opj_stream_create(1 << 16, OPJ_TRUE));
  if (!input) throw internal_error("OpenJPEG could not create an input stream");
  opj_stream_set_user_data(input.get(), &buffer, nullptr);
  opj_stream_set_user_data_length(input.get(), buffer.data.size());
  opj_stream_set_read_function(input.get(), read_bytes);
  opj_stream_set_skip_function(input.get(), skip_read);
  opj_stream_set_seek_function(input.get(), seek_read);

  opj_image_t* raw = nullptr;
  if (!opj_read_header(input.get(), codec.get(), &raw)) {
    opj_image_destroy(raw);
    throw bad_input("wavelet level stream has a malformed J2K header: {}", messages.last_error);
  }
  ImagePtr j2k_image(raw);
  // Check the codestream describes exactly the image our header announced before decoding.
  const uint32_t w = header.width, h = header.height;
  if (j2k_image->numcomps != 3 || j2k_image->x0 != 0 || j2k_image->y0 != 0 || j2k_image->x1 != w || j2k_image->y1 != h)
    throw bad_input("wavelet level stream's J2K image does not match its {}x{} header", w, h);
  for (int c = 0; c < 3; ++c) {
    const opj_image_comp_t& comp = j2k_image->comps[c];
    if (comp.dx != 1 || comp.dy != 1 || comp.prec != kPrecision || comp.sgnd != 1)
      throw bad_input("wavelet level stream's J2K component {} is not a full-size 16-bit signed plane", c);
  }
  if (!opj_decode(codec.get(), input.get(), j2k_image.get()) || !opj_end_decompress(codec.get(), input.get()))
    throw bad_input("wavelet level stream does not decode: {}", messages.last_error);
  for (int c = 0; c < 3; ++c) {
    const opj_image_comp_t& comp = j2k_image->comps[c];
    if (comp.w != w || comp.h != h || comp.data == nullptr || comp.factor != 0)
      throw bad_input("wavelet level stream decoded to a {}x{} component, expected {}x{}", comp.w, comp.h, w, h);
  }
  LevelImage image(w, h);
  const float inverse = 1.0f / scale;
  const size_t texels = image.texels();
  for (int c = 0; c < 3; ++c) {
    const OPJ_INT32* data = j2k_image->comps[c].data;
    for (size_t i = 0; i < texels; ++i) image.rgb[i * 3 + c] = float(data[i]) * inverse;
  }
  return image;
}

}  // namespace rayfold::codec
