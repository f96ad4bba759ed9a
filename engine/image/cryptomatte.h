#pragma once
// Cryptomatte (Psyop's specification, as Blender Cycles writes it): each pixel holds ranked
// (id, coverage) pairs, two per RGBA rank layer "<layer>00", "<layer>01", …, where an id is the
// MurmurHash3 of an object's name stored as the bits of a float; the header attribute
// "cryptomatte/<key>/manifest" maps names to ids. This is the antialiased per-object coverage
// that segmentation needs from renders made elsewhere (docs/layers.md).

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/image/exr.h"
#include "engine/image/image.h"

namespace rayfold {

// MurmurHash3_x86_32 of the bytes (Austin Appleby's reference algorithm).
uint32_t murmur3_32(std::string_view bytes, uint32_t seed = 0);

// The spec keeps an id's float exponent off 0 and 255 (denormal, infinity, NaN) by flipping
// bit 23, so every id survives as an ordinary float; Blender's clamp of the exponent to
// [1, 254] does the same.
uint32_t cryptomatte_float_bits(uint32_t hash);
// murmur3_32(name) with that exponent rule: the bits a pixel holds for `name`.
uint32_t cryptomatte_id(std::string_view name);

struct Cryptomatte {
  std::string key;                           // the attribute key, e.g. "542cafa"
  std::string layer;                         // the channel prefix, e.g. "ViewLayer.CryptoObject"
  std::vector<std::string> ranks;            // the rank layers in order: "<layer>00", "<layer>01", …
  std::map<std::string, uint32_t> manifest;  // name → id as float bits (exponent rule applied)
  // Manifest entries whose hash is not murmur3 of their name: ids still match pixels, but
  // the file was not made by a Cryptomatte we understand, so callers warn.
  std::vector<std::string> mismatched_names;
};

// The object Cryptomatte of `part` (the layer whose name ends in "CryptoObject", or the only
// one there is), with its manifest parsed and checked. Throws BadInput when the part has no
// Cryptomatte, when several exist and none is per object, or for an unsupported hash,
// conversion, sidecar manifest, malformed manifest or missing rank channels.
Cryptomatte find_cryptomatte(const ExrPart& part);
bool has_cryptomatte(const ExrPart& part);

// Per name, the pixel coverage of that object (R = G = B = A): the sum of the weights of every
// (id, coverage) pair, over all ranks, whose id is the name's manifest id. Throws BadInput
// "Cryptomatte manifest has no object 'x'" for a name the manifest lacks.
std::vector<Image> decode_cryptomatte_coverage(const ExrPart& part, const Cryptomatte& cryptomatte,
                                               std::span<const std::string> names);

}  // namespace rayfold
