// load_gltf against malformed KHR_draco_mesh_compression data: a missing attribute id, truncated
// streams, seeded byte flips, mismatched accessors, a point cloud, and each place the bytes can
// live (GLB BIN chunk, external .bin, data: URI). Every case must either load with sane data or
// end in a one-line bad-input Error naming the file; anything else (a crash, another exception)
// fails. Run under -DRAYFOLD_SANITIZE=address too: tinygltf would read out of bounds.

#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <random>

#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "engine/core/error.h"
#include "engine/scene/scene.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string base64(const std::vector<uint8_t>& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = uint32_t{bytes[i]} << 16 | (i + 1 < bytes.size() ? uint32_t{bytes[i + 1]} << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t{bytes[i + 2]} : 0);
    out += digits[(n >> 18) & 63];
    out += digits[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? digits[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? digits[n & 63] : '=';
  }
  return out;
}

const test::TestMesh& torus() {
  static const test::TestMesh mesh = test::make_torus(8, 6, 1.0f, 0.3f);
  return mesh;
}

// A writer holding one node with one Draco-compressed torus.
test::GltfWriter draco_writer(const test::TestMesh& mesh = torus()) {
  test::GltfWriter w;
  w.add_node({{"name", "ring"}, {"mesh", w.add_draco_mesh(mesh, "ring")}});
  return w;
}

json& draco_ext(test::GltfWriter& w) {
  return w.doc()["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
}
json& accessor(test::GltfWriter& w, const char* attribute) {
  json& prim = w.doc()["meshes"][0]["primitives"][0];
  const json& index = std::string(attribute) == "indices" ? prim["indices"] : prim["attributes"][attribute];
  return w.doc()["accessors"][index.get<size_t>()];
}

// Where the Draco stream lies in a GLB written by GltfWriter::write_glb.
struct Span {
  size_t offset = 0, length = 0;
};
Span draco_span(const std::vector<uint8_t>& glb, test::GltfWriter& w) {
  uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  const json& view = w.doc()["bufferViews"][draco_ext(w)["bufferView"].get<size_t>()];
  return {20 + json_length + 8 + view.value("byteOffset", size_t{0}), view["byteLength"].get<size_t>()};
}

enum class Outcome { Loaded, BadInput, Other };

// Loads `path`. A load must give sane data (every index in range, finite unit normals, one uv
// per vertex); an Error must be a one-line bad-input one naming the file. Anything else fails.
Outcome load(const fs::path& path, std::string* message = nullptr) {
  try {
    const Scene scene = load_gltf(path.string());
    EXPECT_EQ(scene.objects.size(), 1u) << path;
    for (const Object& o : scene.objects) {
      const Mesh& m = o.mesh;
      EXPECT_FALSE(m.positions.empty()) << path;
      EXPECT_EQ(m.indices.size() % 3, 0u) << path;
      EXPECT_EQ(m.normals.size(), m.positions.size()) << path;
      EXPECT_EQ(m.uvs.size(), m.positions.size()) << path;
      for (uint32_t i : m.indices) EXPECT_LT(i, m.positions.size()) << path;
      for (const glm::vec3& p : m.positions) EXPECT_TRUE(std::isfinite(p.x + p.y + p.z)) << path;
      for (const glm::vec3& n : m.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-3f) << path;
      for (const glm::vec2& uv : m.uvs) EXPECT_TRUE(std::isfinite(uv.x + uv.y)) << path;
    }
    return Outcome::Loaded;
  } catch (const Error& e) {
    const std::string what = e.what();
    if (message) *message = what;
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find(path.string()), std::string::npos) << "names the file: " << what;
    return e.kind() == ErrorKind::BadInput ? Outcome::BadInput : Outcome::Other;
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": not a rayfold::Error: " << e.what();
  } catch (...) {
    ADD_FAILURE() << path << ": an unknown exception";
  }
  return Outcome::Other;
}

void expect_bad_input(const fs::path& path, const std::string& needle) {
  std::string message;
  EXPECT_EQ(load(path, &message), Outcome::BadInput) << path;
  EXPECT_NE(message.find(needle), std::string::npos) << message;
}

TEST(DracoRobustness, ValidStreamLoadsFromEveryKindOfBuffer) {
  test::ScratchDir dir;
  test::GltfWriter w = draco_writer();
  w.write_glb(dir / "ring.glb");
  w.write_gltf(dir / "ring.gltf");
  EXPECT_EQ(load(dir / "ring.glb"), Outcome::Loaded);
  EXPECT_EQ(load(dir / "ring.gltf"), Outcome::Loaded);
  // The same buffer as a data: URI.
  json doc = w.doc();
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(read_bytes(dir / "ring.bin"));
  std::ofstream(dir / "inline.gltf") << doc.dump();
  EXPECT_EQ(load(dir / "inline.gltf"), Outcome::Loaded);
}

// (a) The extension names a Draco attribute id the stream does not have: tinygltf 2.7 would
// dereference the null attribute.
TEST(DracoRobustness, MissingAttributeIdIsBadInput) {
  test::ScratchDir dir;
  for (const char* attribute : {"POSITION", "NORMAL", "TEXCOORD_0"}) {
    test::GltfWriter w = draco_writer();
    draco_ext(w)["attributes"][attribute] = 99;
    const std::string name = std::string(attribute) + ".glb";
    w.write_glb(dir / name);
    expect_bad_input(dir / name, std::string("attribute '") + attribute + "' refers to Draco attribute id 99");
    expect_bad_input(dir / name, "object 'ring'");
  }
  // In an external .bin and a data: URI, the bytes are found and checked all the same.
  test::GltfWriter w = draco_writer();
  draco_ext(w)["attributes"]["NORMAL"] = 7;
  w.write_gltf(dir / "external.gltf");
  expect_bad_input(dir / "external.gltf", "refers to Draco attribute id 7");
  json doc = w.doc();
  doc["buffers"][0]["uri"] = "data:application/gltf-buffer;base64," + base64(read_bytes(dir / "external.bin"));
  std::ofstream(dir / "inline.gltf") << doc.dump();
  expect_bad_input(dir / "inline.gltf", "refers to Draco attribute id 7");
  // An id tinygltf would truncate to an int.
  test::GltfWriter big = draco_writer();
  draco_ext(big)["attributes"]["POSITION"] = int64_t{1} << 32;
  big.write_glb(dir / "big.glb");
  expect_bad_input(dir / "big.glb", "attribute 'POSITION' has an invalid Draco id");
}

// (b) The stream cut short: by a shorter buffer view, and by a .bin file shorter than declared.
TEST(DracoRobustness, TruncatedStreamIsBadInput) {
  test::ScratchDir dir;
  size_t full = 0;
  {
    test::GltfWriter w = draco_writer();
    full = w.doc()["bufferViews"][draco_ext(w)["bufferView"].get<size_t>()]["byteLength"].get<size_t>();
  }
  ASSERT_GT(full, 64u);
  int loaded = 0, refused = 0;
  for (size_t length : {size_t{0}, size_t{1}, size_t{4}, size_t{8}, size_t{16}, size_t{32}, full / 4, full / 2,
                        full * 3 / 4, full - 8, full - 2, full - 1}) {
    test::GltfWriter w = draco_writer();
    w.doc()["bufferViews"][draco_ext(w)["bufferView"].get<size_t>()]["byteLength"] = length;
    const std::string name = "cut" + std::to_string(length) + ".glb";
    w.write_glb(dir / name);
    const Outcome outcome = load(dir / name);
    EXPECT_NE(outcome, Outcome::Other) << name;
    (outcome == Outcome::Loaded ? loaded : refused)++;
    // A stream cut to half or less cannot hold the mesh.
    if (length <= full / 2) {
      EXPECT_EQ(outcome, Outcome::BadInput) << name;
    }
  }
  std::cout << "[ truncation ] " << full << "-byte Draco stream cut 12 ways: " << loaded << " loaded, " << refused
            << " bad input\n";
  test::GltfWriter w = draco_writer();
  w.write_gltf(dir / "short.gltf");
  std::vector<uint8_t> bin = read_bytes(dir / "short.bin");
  bin.resize(bin.size() / 2);
  write_bytes(dir / "short.bin", bin);
  expect_bad_input(dir / "short.gltf", "bytes, not its byteLength");
}

// (c) One byte of the stream changed, at 50 seeded-random positions, one file each.
TEST(DracoRobustness, ByteFlipsLoadOrFailCleanly) {
  test::ScratchDir dir;
  test::GltfWriter w = draco_writer();
  w.write_glb(dir / "ring.glb");
  const std::vector<uint8_t> original = read_bytes(dir / "ring.glb");
  const Span span = draco_span(original, w);
  ASSERT_LE(span.offset + span.length, original.size());
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<size_t> position(0, span.length - 1);
  std::uniform_int_distribution<int> mask(1, 255);
  int loaded = 0, refused = 0;
  std::map<std::string, int> reasons;
  for (int flip = 0; flip < 50; ++flip) {
    std::vector<uint8_t> bytes = original;
    const size_t at = position(rng);
    bytes[span.offset + at] ^= static_cast<uint8_t>(mask(rng));
    const fs::path path = dir / ("flip" + std::to_string(flip) + ".glb");
    write_bytes(path, bytes);
    std::string message;
    const Outcome outcome = load(path, &message);
    EXPECT_NE(outcome, Outcome::Other) << "flip at Draco byte " << at;
    if (outcome == Outcome::Loaded) ++loaded;
    if (outcome == Outcome::BadInput) {
      ++refused;
      // The reason, without the file and object context.
      const size_t colon = message.find(": "), context = message.find(" (file");
      reasons[message.substr(colon + 2, context == std::string::npos ? std::string::npos : context - colon - 2)]++;
    }
  }
  EXPECT_EQ(loaded + refused, 50);
  std::cout << "[ byte flips ] " << span.length << "-byte Draco stream, 50 flips: " << loaded << " loaded, " << refused
            << " bad input\n";
  for (const auto& [reason, count] : reasons) std::cout << "[ byte flips ]   " << count << " x " << reason << "\n";
}

TEST(DracoRobustness, AccessorsThatDisagreeWithTheStreamAreBadInput) {
  test::ScratchDir dir;
  auto variant = [&](const std::string& name, auto&& edit, const test::TestMesh& mesh = torus()) {
    test::GltfWriter w = draco_writer(mesh);
    edit(w);
    w.write_glb(dir / name);
    return dir / name;
  };
  expect_bad_input(variant("indices_count.glb", [](test::GltfWriter& w) { accessor(w, "indices")["count"] = 6; }),
                   "the indices accessor's count is 6");
  expect_bad_input(variant("position_count.glb", [](test::GltfWriter& w) { accessor(w, "POSITION")["count"] = 3; }),
                   "attribute 'POSITION' has an accessor count of 3");
  // tinygltf would write 3 components per point where the accessor holds 2, or, with more than
  // four, overrun its four-value scratch array.
  expect_bad_input(variant("normal_type.glb", [](test::GltfWriter& w) { accessor(w, "NORMAL")["type"] = "VEC2"; }),
                   "attribute 'NORMAL' has 3 components in the Draco mesh but 2 in its accessor");
  expect_bad_input(variant("normal_mat.glb", [](test::GltfWriter& w) { accessor(w, "NORMAL")["type"] = "MAT4"; }),
                   "attribute 'NORMAL' must be a SCALAR or VECn accessor");
  expect_bad_input(variant("normal_ctype.glb",
                           [](test::GltfWriter& w) { accessor(w, "NORMAL")["componentType"] = 5130; }),
                   "attribute 'NORMAL' has an invalid component type 5130");
  // Float indices: tinygltf would copy 12 bytes per triangle from a 3-byte array.
  expect_bad_input(variant("float_indices.glb",
                           [](test::GltfWriter& w) { accessor(w, "indices")["componentType"] = 5126; }),
                   "the indices accessor must be unsigned byte, short or int scalars");
  // More points than unsigned bytes can index: tinygltf would silently wrap the indices.
  const test::TestMesh big = test::make_torus(20, 16, 1.0f, 0.3f);
  ASSERT_GT(big.positions.size(), 256u);
  expect_bad_input(variant(
                       "byte_indices.glb", [](test::GltfWriter& w) { accessor(w, "indices")["componentType"] = 5121; },
                       big),
                   "points do not fit the indices accessor's component type");
  expect_bad_input(variant("no_indices.glb",
                           [](test::GltfWriter& w) { w.doc()["meshes"][0]["primitives"][0].erase("indices"); }),
                   "the primitive needs an in-range 'indices' accessor");
}

TEST(DracoRobustness, PointCloudStreamIsBadInput) {
  test::ScratchDir dir;
  draco::PointCloudBuilder builder;
  builder.Start(3);
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const float points[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (uint32_t i = 0; i < 3; ++i) builder.SetAttributeValueForPoint(pos, draco::PointIndex(i), points[i]);
  std::unique_ptr<draco::PointCloud> cloud = builder.Finalize(false);
  ASSERT_TRUE(cloud);
  draco::EncoderBuffer encoded;
  ASSERT_TRUE(draco::Encoder().EncodePointCloudToBuffer(*cloud, &encoded).ok());
  test::GltfWriter w = draco_writer();
  draco_ext(w)["bufferView"] = w.add_view(encoded.data(), encoded.size());
  w.write_glb(dir / "cloud.glb");
  expect_bad_input(dir / "cloud.glb", "the Draco data is not a triangle mesh");
}

// tinygltf 2.7 bounds the BIN chunk without its 8-byte header; a chunk whose length reaches the
// end of the file would be copied 8 bytes past it.
TEST(DracoRobustness, BinChunkOverrunningTheFileIsBadInput) {
  test::ScratchDir dir;
  test::GltfWriter w = draco_writer();
  const size_t padded = (w.doc()["buffers"][0]["byteLength"].get<size_t>() + 3) / 4 * 4;
  w.doc()["buffers"][0]["byteLength"] = padded + 8;
  w.write_glb(dir / "overrun.glb");
  std::vector<uint8_t> bytes = read_bytes(dir / "overrun.glb");
  uint32_t json_length = 0, bin_length = 0;
  std::memcpy(&json_length, bytes.data() + 12, 4);
  std::memcpy(&bin_length, bytes.data() + 20 + json_length, 4);
  ASSERT_EQ(bin_length, padded);
  ASSERT_EQ(20 + json_length + 8 + bin_length, bytes.size());
  bin_length += 8;
  std::memcpy(bytes.data() + 20 + json_length, &bin_length, 4);
  write_bytes(dir / "overrun.glb", bytes);
  expect_bad_input(dir / "overrun.glb", "BIN chunk");
}

}  // namespace
}  // namespace rayfold
