#pragma once
// OpenEXR files as plain data: parts holding named float channels. This covers both layouts we
// meet: single-part multi-layer files (Blender Cycles: "ViewLayer.Combined.R") and the
// multi-part files our own renderer writes (a part per object: "floor" with "diffuse.R", ...).
//
// A layer is a channel-name prefix; its channels are "<prefix>.<letter>". All pixel data is
// float, width·height values per channel, row-major with the top row first, like Image.

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "engine/image/image.h"

namespace rayfold {

struct ExrChannel {
  std::string name;  // the full channel name, e.g. "ViewLayer.Combined.R"
  std::vector<float> pixels;
};

struct ExrPart {
  std::string name;  // the part name; empty for a single-part file without one
  int width = 0;
  int height = 0;
  std::vector<ExrChannel> channels;  // as read: in the file's (alphabetical) order
  // Every string attribute of the header except the structural "name" and "type"; Cycles puts
  // its Cryptomatte metadata here ("cryptomatte/<key>/manifest" is a JSON object).
  std::map<std::string, std::string> string_attributes;

  const ExrChannel* find_channel(std::string_view full_name) const;
  ExrChannel* find_channel(std::string_view full_name);
  // Throws BadInput "EXR has no channel '...'" when absent.
  const ExrChannel& channel(std::string_view full_name) const;

  // Whether any channel is named "<prefix>.<something>".
  bool has_layer(std::string_view prefix) const;
  // The distinct prefixes (everything before the last '.') in channel order; "" for
  // unprefixed channels such as a plain "R".
  std::vector<std::string> layer_names() const;

  // The layer as RGBA. Without letters the layer's channels decide: R,G,B[,A] or r,g,b[,a]
  // (Cryptomatte) map in order, a missing alpha reads as 1, and a layer of a single channel
  // ("mask.Y", "mask.A", "IndexOB.X") is replicated into all four. With letters (e.g. "RGB",
  // "rgba", "Y") exactly those channels are read: four map to RGBA, three to RGB with alpha 1,
  // one is replicated. An empty prefix means unprefixed channels ("R", "G", ...).
  Image layer_rgba(std::string_view prefix, std::string_view letters = {}) const;

  // Appends the channels "<prefix>.<letter>" from image. "RGBA" (or any four letters) writes all
  // four components, three letters write RGB, one letter writes alpha if it is 'A'/'a' and red
  // otherwise (a scalar image keeps its value in red, as layer_rgba replicates it there). An
  // empty part takes the image's size; otherwise sizes must match. Existing names are an error.
  void add_layer(std::string_view prefix, const Image& image, std::string_view letters = "RGBA");
};

struct ExrFile {
  std::vector<ExrPart> parts;

  const ExrPart* find_part(std::string_view name) const;
  // Throws BadInput "EXR has no part '...'" when absent.
  const ExrPart& part(std::string_view name) const;
};

struct ExrReadOptions {
  // NaN and infinity are refused by default: one such value poisons a least-squares solve far
  // from where it entered, so we stop at the file and pixel that holds it.
  bool allow_non_finite = false;
};

// Lossless codecs only: this is measurement data.
enum class ExrCompression { None, Rle, Zips, Zip, Piz };

// Reads every part of any flat EXR (scanline or tiled; HALF, FLOAT and UINT channels all become
// float). Each part is sized to its display window; pixels outside the data window are 0.
// Throws BadInput naming the file for missing, truncated or corrupt files, deep or subsampled
// data, and (by default) non-finite values.
ExrFile read_exr(const std::filesystem::path& path, const ExrReadOptions& options = {});

// Writes FLOAT channels: one part as a plain scanline file, several as a multi-part file (part
// names are then required and unique, and all parts must have one size: OpenEXR requires a
// common display window). Atomic: the file is complete or absent.
void write_exr(const std::filesystem::path& path, const ExrFile& file,
               ExrCompression compression = ExrCompression::Zip);

// A layer of the first part as RGBA, by ExrPart::layer_rgba's rules (default: the unprefixed
// R, G, B[, A] or single channel of an ordinary RGBA file).
Image read_exr_rgba(const std::filesystem::path& path, std::string_view layer = {}, const ExrReadOptions& options = {});
// A single-part file with channels R, G, B, A.
void write_exr_rgba(const std::filesystem::path& path, const Image& image,
                    ExrCompression compression = ExrCompression::Zip);

// Lets OpenEXR (de)compress a file's blocks on every core, once per process; the files' bytes do
// not change (blocks stay in file order). The readers and writers here call it themselves.
void use_all_cores_for_exr();

}  // namespace rayfold
