#include "engine/image/exr.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <mutex>
#include <new>
#include <set>
#include <thread>
#include <utility>

#include <fmt/ranges.h>

#include "engine/core/error.h"
#include "engine/core/file_io.h"

namespace rayfold {
namespace fs = std::filesystem;
namespace {

// A corrupt header can claim any size; refusing absurd ones keeps a bad file a clean BadInput
// instead of an allocation failure. 2^28 pixels is a 16k x 16k image; 2^30 floats are 4 GiB.
constexpr int64_t kMaxPixelsPerPart = int64_t{1} << 28;
constexpr int64_t kMaxFloatsPerPart = int64_t{1} << 30;

// Header attributes that describe the file's structure rather than its content.
bool is_structural_attribute(std::string_view name) {
  static const std::set<std::string_view> names = {
      "channels",           "compression",       "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
      "screenWindowCenter", "screenWindowWidth", "tiles",      "name",          "type",      "version",
      "chunkCount"};
  return names.contains(name);
}

std::string channel_name(std::string_view prefix, char letter) {
  std::string name(prefix);
  if (!name.empty()) name += '.';
  name += letter;
  return name;
}

size_t pixel_count(int width, int height) { return static_cast<size_t>(width) * static_cast<size_t>(height); }

Error missing_channel(const ExrPart& part, std::string_view full_name) {
  if (part.name.empty()) return bad_input("EXR has no channel '{}'", full_name);
  return bad_input("EXR has no channel '{}' in part '{}'", full_name, part.name);
}

std::string describe_part(const ExrPart& part, int index) {
  return part.name.empty() ? fmt::format("part {}", index) : fmt::format("part '{}'", part.name);
}

ExrPart read_part(Imf::MultiPartInputFile& file, int index) {
  const Imf::Header& header = file.header(index);
  if (header.hasType() && Imf::isDeepData(header.type()))
    throw bad_input("deep EXR data is not supported (part {})", index);

  const Imath::Box2i display = header.displayWindow();
  const Imath::Box2i data = header.dataWindow();
  const int64_t width = int64_t{display.max.x} - display.min.x + 1;
  const int64_t height = int64_t{display.max.y} - display.min.y + 1;
  const int64_t data_width = int64_t{data.max.x} - data.min.x + 1;
  const int64_t data_height = int64_t{data.max.y} - data.min.y + 1;
  if (width < 1 || height < 1 || width * height > kMaxPixelsPerPart || data_width < 1 || data_height < 1 ||
      data_width * data_height > kMaxPixelsPerPart)
    throw bad_input("EXR part {} has an invalid or oversized window ({}x{} display, {}x{} data)", index, width, height,
                    data_width, data_height);

  ExrPart part;
  part.name = header.hasName() ? header.name() : std::string();
  part.width = static_cast<int>(width);
  part.height = static_cast<int>(height);
  for (auto it = header.begin(); it != header.end(); ++it) {
    if (is_structural_attribute(it.name())) continue;
    if (const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
      part.string_attributes.emplace(it.name(), text->value());
  }

  // The common case, data window == display window, reads straight into the channels; otherwise
  // we read the data window and copy its overlap with the display window.
  const bool direct = data == display;
  int64_t channel_count = 0;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) ++channel_count;
  if (channel_count * (width * height + (direct ? 0 : data_width * data_height)) > kMaxFloatsPerPart)
    throw bad_input("EXR part {} is too large to read ({} channels of {}x{})", index, channel_count, width, height);
  std::vector<std::vector<float>> data_buffers;
  Imf::FrameBuffer frame_buffer;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
      throw bad_input("subsampled EXR channel '{}' is not supported", it.name());
    ExrChannel& channel = part.channels.emplace_back();
    channel.name = it.name();
    channel.pixels.assign(pixel_count(part.width, part.height), 0.0f);
    float* target = channel.pixels.data();
    if (!direct) {
      data_buffers.emplace_back(static_cast<size_t>(data_width * data_height), 0.0f);
      target = data_buffers.back().data();
    }
    frame_buffer.insert(it.name(), Imf::Slice::Make(Imf::FLOAT, target, data, sizeof(float),
                                                    sizeof(float) * static_cast<size_t>(data_width)));
  }
  Imf::InputPart input(file, index);
  input.setFrameBuffer(frame_buffer);
  input.readPixels(data.min.y, data.max.y);

  if (!direct) {
    const int x0 = std::max(data.min.x, display.min.x), x1 = std::min(data.max.x, display.max.x);
    const int y0 = std::max(data.min.y, display.min.y), y1 = std::min(data.max.y, display.max.y);
    for (size_t c = 0; c < part.channels.size(); ++c) {
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const size_t from = static_cast<size_t>(y - data.min.y) * static_cast<size_t>(data_width) +
                              static_cast<size_t>(x - data.min.x);
          const size_t to = static_cast<size_t>(y - display.min.y) * static_cast<size_t>(part.width) +
                            static_cast<size_t>(x - display.min.x);
          part.channels[c].pixels[to] = data_buffers[c][from];
        }
      }
    }
  }
  return part;
}

void check_finite(const ExrPart& part, int index) {
  for (const ExrChannel& channel : part.channels) {
    const auto bad =
        std::find_if(channel.pixels.begin(), channel.pixels.end(), [](float v) { return !std::isfinite(v); });
    if (bad == channel.pixels.end()) continue;
    const auto offset = static_cast<size_t>(bad - channel.pixels.begin());
    const size_t width = static_cast<size_t>(part.width);
    throw bad_input("non-finite value {} in channel '{}' of {} at pixel ({}, {})", *bad, channel.name,
                    describe_part(part, index), offset % width, offset / width);
  }
}

Imf::Compression to_imf(ExrCompression compression) {
  switch (compression) {
    case ExrCompression::None: return Imf::NO_COMPRESSION;
    case ExrCompression::Rle: return Imf::RLE_COMPRESSION;
    case ExrCompression::Zips: return Imf::ZIPS_COMPRESSION;
    case ExrCompression::Zip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::Piz: return Imf::PIZ_COMPRESSION;
  }
  return Imf::ZIP_COMPRESSION;
}

// Everything OpenEXR would reject, or write wrongly, is caught here before a byte is written.
void validate_for_writing(const ExrFile& file) {
  if (file.parts.empty()) throw internal_error("cannot write an EXR with no parts");
  std::set<std::string_view> part_names;
  for (size_t p = 0; p < file.parts.size(); ++p) {
    const ExrPart& part = file.parts[p];
    const std::string where = describe_part(part, static_cast<int>(p));
    if (file.parts.size() > 1) {
      if (part.name.empty()) throw internal_error("EXR {} needs a name in a multi-part file", where);
      if (!part_names.insert(part.name).second) throw internal_error("EXR part name '{}' is used twice", part.name);
    }
    if (part.width < 1 || part.height < 1)
      throw internal_error("EXR {} has size {}x{}", where, part.width, part.height);
    // All parts share one display window; OpenEXR refuses a multi-part file where they differ.
    const ExrPart& first = file.parts[0];
    if (part.width != first.width || part.height != first.height)
      throw internal_error("all parts of a multi-part EXR must have one size: {} is {}x{}, {} is {}x{}", where,
                           part.width, part.height, describe_part(first, 0), first.width, first.height);
    if (part.channels.empty()) throw internal_error("EXR {} has no channels", where);
    std::set<std::string_view> channel_names;
    for (const ExrChannel& channel : part.channels) {
      if (channel.name.empty()) throw internal_error("EXR {} has a channel without a name", where);
      if (!channel_names.insert(channel.name).second)
        throw internal_error("EXR {} has channel '{}' twice", where, channel.name);
      if (channel.pixels.size() != pixel_count(part.width, part.height))
        throw internal_error("EXR channel '{}' of {} holds {} values, expected {}x{}", channel.name, where,
                             channel.pixels.size(), part.width, part.height);
    }
    for (const auto& [name, value] : part.string_attributes)
      if (name.empty() || is_structural_attribute(name))
        throw internal_error("EXR {} cannot carry a string attribute named '{}'", where, name);
  }
}

Imf::Header make_header(const ExrPart& part, Imf::Compression compression, bool multi_part) {
  Imf::Header header(part.width, part.height);
  header.compression() = compression;
  if (!part.name.empty()) header.setName(part.name);
  if (multi_part) header.setType(Imf::SCANLINEIMAGE);
  for (const ExrChannel& channel : part.channels) header.channels().insert(channel.name, Imf::Channel(Imf::FLOAT));
  for (const auto& [name, value] : part.string_attributes) header.insert(name, Imf::StringAttribute(value));
  return header;
}

Imf::FrameBuffer make_frame_buffer(const ExrPart& part) {
  Imf::FrameBuffer frame_buffer;
  const size_t row_bytes = sizeof(float) * static_cast<size_t>(part.width);
  for (const ExrChannel& channel : part.channels) {
    // OpenEXR's Slice takes a mutable pointer even for output; it only reads through it.
    auto* base = reinterpret_cast<char*>(const_cast<float*>(channel.pixels.data()));
    frame_buffer.insert(channel.name, Imf::Slice(Imf::FLOAT, base, sizeof(float), row_bytes));
  }
  return frame_buffer;
}

}  // namespace

const ExrChannel* ExrPart::find_channel(std::string_view full_name) const {
  const auto it =
      std::find_if(channels.begin(), channels.end(), [&](const ExrChannel& c) { return c.name == full_name; });
  return it == channels.end() ? nullptr : &*it;
}

ExrChannel* ExrPart::find_channel(std::string_view full_name) {
  return const_cast<ExrChannel*>(std::as_const(*this).find_channel(full_name));
}

const ExrChannel& ExrPart::channel(std::string_view full_name) const {
  if (const ExrChannel* found = find_channel(full_name)) return *found;
  throw missing_channel(*this, full_name);
}

bool ExrPart::has_layer(std::string_view prefix) const {
  return std::any_of(channels.begin(), channels.end(), [&](const ExrChannel& c) {
    if (prefix.empty()) return c.name.find('.') == std::string::npos;
    return c.name.size() > prefix.size() + 1 && c.name.starts_with(prefix) && c.name[prefix.size()] == '.';
  });
}

std::vector<std::string> ExrPart::layer_names() const {
  std::vector<std::string> names;
  for (const ExrChannel& c : channels) {
    const size_t dot = c.name.rfind('.');
    std::string layer = dot == std::string::npos ? std::string() : c.name.substr(0, dot);
    if (std::find(names.begin(), names.end(), layer) == names.end()) names.push_back(std::move(layer));
  }
  return names;
}

Image ExrPart::layer_rgba(std::string_view prefix, std::string_view letters) const {
  std::string chosen(letters);
  if (chosen.empty()) {
    // The channels directly in this layer: "<prefix>.<letter>" with no further '.'.
    std::vector<std::string> suffixes;
    for (const ExrChannel& c : channels) {
      if (!prefix.empty() &&
          !(c.name.size() > prefix.size() + 1 && c.name.starts_with(prefix) && c.name[prefix.size()] == '.'))
        continue;
      const std::string suffix = prefix.empty() ? c.name : c.name.substr(prefix.size() + 1);
      if (suffix.find('.') == std::string::npos) suffixes.push_back(suffix);
    }
    const auto has = [&](const char* s) { return std::find(suffixes.begin(), suffixes.end(), s) != suffixes.end(); };
    if (has("R")) chosen = has("A") ? "RGBA" : "RGB";
    else if (has("r")) chosen = has("a") ? "rgba" : "rgb";
    else if (suffixes.size() == 1 && suffixes[0].size() == 1) chosen = suffixes[0];
    else if (suffixes.empty()) throw missing_channel(*this, channel_name(prefix, 'R'));
    else
      throw bad_input("EXR layer '{}' has channels {}; say which to read as RGBA", prefix, fmt::join(suffixes, ", "));
  }
  if (chosen.size() != 1 && chosen.size() != 3 && chosen.size() != 4)
    throw internal_error("layer_rgba reads 1, 3 or 4 channels, not '{}'", chosen);

  std::vector<const ExrChannel*> sources;
  for (char letter : chosen) sources.push_back(&channel(channel_name(prefix, letter)));
  Image image(width, height, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  const auto pixels = image.pixels();
  for (size_t i = 0; i < pixels.size(); ++i) {
    if (sources.size() == 1) {
      pixels[i] = glm::vec4(sources[0]->pixels[i]);
    } else {
      for (size_t c = 0; c < sources.size(); ++c) pixels[i][static_cast<int>(c)] = sources[c]->pixels[i];
    }
  }
  return image;
}

void ExrPart::add_layer(std::string_view prefix, const Image& image, std::string_view letters) {
  if (letters.size() != 1 && letters.size() != 3 && letters.size() != 4)
    throw internal_error("add_layer writes 1, 3 or 4 channels, not '{}'", letters);
  if (channels.empty() && width == 0 && height == 0) {
    width = image.width();
    height = image.height();
  }
  if (image.width() != width || image.height() != height)
    throw internal_error("layer '{}' is {}x{} but EXR part '{}' is {}x{}", prefix, image.width(), image.height(), name,
                         width, height);
  for (char letter : letters)
    if (find_channel(channel_name(prefix, letter)))
      throw internal_error("EXR part '{}' already has channel '{}'", name, channel_name(prefix, letter));

  const auto pixels = image.pixels();
  for (size_t k = 0; k < letters.size(); ++k) {
    const char letter = letters[k];
    const int component = letters.size() > 1 ? static_cast<int>(k) : (letter == 'A' || letter == 'a') ? 3 : 0;
    ExrChannel channel{channel_name(prefix, letter), std::vector<float>(pixels.size())};
    for (size_t i = 0; i < pixels.size(); ++i) channel.pixels[i] = pixels[i][component];
    channels.push_back(std::move(channel));
  }
}

const ExrPart* ExrFile::find_part(std::string_view name) const {
  const auto it = std::find_if(parts.begin(), parts.end(), [&](const ExrPart& p) { return p.name == name; });
  return it == parts.end() ? nullptr : &*it;
}

const ExrPart& ExrFile::part(std::string_view name) const {
  if (const ExrPart* found = find_part(name)) return *found;
  throw bad_input("EXR has no part '{}'", name);
}

void use_all_cores_for_exr() {
  // Zip (de)compression was a tenth of `infer`'s CPU time, on one core: the gold frames read and
  // every inferred texture written.
  static std::once_flag once;
  std::call_once(once, [] { Imf::setGlobalThreadCount(int(std::max(1u, std::thread::hardware_concurrency()))); });
}

ExrFile read_exr(const fs::path& path, const ExrReadOptions& options) {
  use_all_cores_for_exr();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw bad_input("cannot read EXR: no such file").in_file(path.string());
  ExrFile file;
  try {
    Imf::MultiPartInputFile input(path.c_str());
    for (int p = 0; p < input.parts(); ++p) {
      file.parts.push_back(read_part(input, p));
      if (!options.allow_non_finite) check_finite(file.parts.back(), p);
    }
  } catch (Error& e) {
    throw e.in_file(path.string());
  } catch (const std::bad_alloc&) {
    throw bad_input("EXR too large to read").in_file(path.string());
  } catch (const std::exception& e) {
    // Iex exceptions (truncated, corrupt, not an EXR at all) carry OpenEXR's own description.
    throw bad_input("cannot read EXR: {}", e.what()).in_file(path.string());
  }
  return file;
}

void write_exr(const fs::path& path, const ExrFile& file, ExrCompression compression) {
  use_all_cores_for_exr();
  try {
    validate_for_writing(file);
    AtomicOutput output(path);
    const bool multi_part = file.parts.size() > 1;
    {
      std::vector<Imf::Header> headers;
      for (const ExrPart& part : file.parts) headers.push_back(make_header(part, to_imf(compression), multi_part));
      if (!multi_part) {
        Imf::OutputFile out(output.temp_path().c_str(), headers[0]);
        out.setFrameBuffer(make_frame_buffer(file.parts[0]));
        out.writePixels(file.parts[0].height);
      } else {
        Imf::MultiPartOutputFile out(output.temp_path().c_str(), headers.data(), static_cast<int>(headers.size()));
        for (size_t p = 0; p < file.parts.size(); ++p) {
          Imf::OutputPart part(out, static_cast<int>(p));
          part.setFrameBuffer(make_frame_buffer(file.parts[p]));
          part.writePixels(file.parts[p].height);
        }
      }
    }  // the file is closed (and its offset table written) before it is moved into place
    output.commit();
  } catch (Error& e) {
    throw e.in_file(path.string());
  } catch (const std::exception& e) {
    throw internal_error("cannot write EXR: {}", e.what()).in_file(path.string());
  }
}

Image read_exr_rgba(const fs::path& path, std::string_view layer, const ExrReadOptions& options) {
  const ExrFile file = read_exr(path, options);
  try {
    return file.parts.at(0).layer_rgba(layer);
  } catch (Error& e) {
    throw e.in_file(path.string());
  }
}

void write_exr_rgba(const fs::path& path, const Image& image, ExrCompression compression) {
  ExrFile file;
  file.parts.emplace_back().add_layer("", image, "RGBA");
  write_exr(path, file, compression);
}

}  // namespace rayfold
