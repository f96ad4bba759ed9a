#include "engine/codec/level_image.h"

#include <cstring>

#include "engine/core/error.h"

namespace rayfold::codec {

double mean_squared_error(const LevelImage& a, const LevelImage& b) {
  if (a.width != b.width || a.height != b.height)
    throw internal_error("mean_squared_error of a {}x{} and a {}x{} image", a.width, a.height, b.width, b.height);
  if (a.rgb.empty()) return 0.0;
  double sum = 0.0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = double(a.rgb[i]) - double(b.rgb[i]);
    sum += d * d;
  }
  return sum / double(a.rgb.size());
}

const char* to_string(LevelCodec codec) {
  switch (codec) {
    case LevelCodec::Dct: return "dct";
    case LevelCodec::Wavelet: return "wavelet";
  }
  return "unknown";
}

LevelCodec parse_level_codec(const char* name) {
  if (std::strcmp(name, "dct") == 0) return LevelCodec::Dct;
  if (std::strcmp(name, "wavelet") == 0) return LevelCodec::Wavelet;
  throw usage_error("unknown level codec '{}' (expected dct or wavelet)", name);
}

}  // namespace rayfold::codec
