#include "tests/support/gltf_writer.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

namespace rayfold::test {
namespace {

constexpr int kFloat = 5126;
constexpr int kUnsignedInt = 5125;

void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

nlohmann::json bounds(const std::vector<float>& values, size_t components, bool max) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t c = 0; c < components; ++c) {
    float v = values[c];
    for (size_t i = c; i < values.size(); i += components) v = max ? std::max(v, values[i]) : std::min(v, values[i]);
    out.push_back(v);
  }
  return out;
}

template <typename V>
std::vector<float> flatten(const std::vector<V>& v) {
  std::vector<float> out;
  for (const V& x : v)
    for (int c = 0; c < V::length(); ++c) out.push_back(x[c]);
  return out;
}

}  // namespace

TestMesh make_level_quad(float half, float height) {
  TestMesh m;
  m.positions = {{-half, height, -half}, {half, height, -half}, {half, height, half}, {-half, height, half}};
  m.normals.assign(4, {0, 1, 0});
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.indices = {0, 2, 1, 0, 3, 2};
  return m;
}

TestMesh make_torus(int rings, int sides, float major_radius, float minor_radius) {
  TestMesh mesh;
  const float two_pi = 6.28318530718f;
  for (int i = 0; i <= rings; ++i) {
    const float u = static_cast<float>(i) / static_cast<float>(rings);
    const float phi = two_pi * u;
    for (int j = 0; j <= sides; ++j) {
      const float v = static_cast<float>(j) / static_cast<float>(sides);
      const float theta = two_pi * v;
      const glm::vec3 ring(std::cos(phi), 0.0f, -std::sin(phi));
      const glm::vec3 normal = std::cos(theta) * ring + std::sin(theta) * glm::vec3(0.0f, 1.0f, 0.0f);
      mesh.positions.push_back(major_radius * ring + minor_radius * normal);
      mesh.normals.push_back(normal);
      mesh.uvs.push_back(glm::vec2(u, v));
    }
  }
  const uint32_t stride = static_cast<uint32_t>(sides + 1);
  for (uint32_t i = 0; i < static_cast<uint32_t>(rings); ++i)
    for (uint32_t j = 0; j < static_cast<uint32_t>(sides); ++j) {
      const uint32_t a = i * stride + j, b = (i + 1) * stride + j, c = (i + 1) * stride + j + 1, d = i * stride + j + 1;
      mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
    }
  return mesh;
}

GltfWriter::GltfWriter() {
  doc_ = {{"asset", {{"version", "2.0"}, {"generator", "rayfold tests"}}},
          {"scene", 0},
          {"scenes", nlohmann::json::array({{{"nodes", nlohmann::json::array()}}})},
          {"nodes", nlohmann::json::array()},
          {"meshes", nlohmann::json::array()},
          {"accessors", nlohmann::json::array()},
          {"bufferViews", nlohmann::json::array()},
          {"buffers", nlohmann::json::array({{{"byteLength", 0}}})}};
}

int GltfWriter::add_view(const void* data, size_t bytes) {
  while (bin_.size() % 4) bin_.push_back(0);
  const size_t offset = bin_.size();
  bin_.resize(offset + bytes);
  std::memcpy(bin_.data() + offset, data, bytes);
  doc_["buffers"][0]["byteLength"] = bin_.size();
  doc_["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
  return static_cast<int>(doc_["bufferViews"].size()) - 1;
}

int GltfWriter::add_accessor(int view, int component_type, size_t count, const std::string& type) {
  nlohmann::json a = {{"componentType", component_type}, {"count", count}, {"type", type}};
  if (view >= 0) a["bufferView"] = view;
  doc_["accessors"].push_back(a);
  return static_cast<int>(doc_["accessors"].size()) - 1;
}

int GltfWriter::add_mesh(const TestMesh& mesh, const std::string& name, bool with_uvs, bool with_normals) {
  auto float_attribute = [&](const std::vector<float>& values, size_t components, const char* type) {
    const int view = add_view(values.data(), values.size() * sizeof(float));
    const int a = add_accessor(view, kFloat, values.size() / components, type);
    doc_["accessors"][static_cast<size_t>(a)]["min"] = bounds(values, components, false);
    doc_["accessors"][static_cast<size_t>(a)]["max"] = bounds(values, components, true);
    return a;
  };
  nlohmann::json attributes = {{"POSITION", float_attribute(flatten(mesh.positions), 3, "VEC3")}};
  if (with_normals) attributes["NORMAL"] = float_attribute(flatten(mesh.normals), 3, "VEC3");
  if (with_uvs) attributes["TEXCOORD_0"] = float_attribute(flatten(mesh.uvs), 2, "VEC2");
  const int index_view = add_view(mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
  const int indices = add_accessor(index_view, kUnsignedInt, mesh.indices.size(), "SCALAR");
  doc_["meshes"].push_back(
      {{"name", name}, {"primitives", nlohmann::json::array({{{"attributes", attributes}, {"indices", indices}}})}});
  return static_cast<int>(doc_["meshes"].size()) - 1;
}

int GltfWriter::add_draco_mesh(const TestMesh& mesh, const std::string& name, DracoBits bits) {
  const int faces = static_cast<int>(mesh.indices.size() / 3);
  draco::TriangleSoupMeshBuilder builder;
  builder.Start(faces);
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int nrm = builder.AddAttribute(draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32);
  const int tex = builder.AddAttribute(draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32);
  for (int f = 0; f < faces; ++f) {
    const uint32_t* c = &mesh.indices[static_cast<size_t>(3 * f)];
    const draco::FaceIndex face(static_cast<uint32_t>(f));
    builder.SetAttributeValuesForFace(pos, face, &mesh.positions[c[0]], &mesh.positions[c[1]], &mesh.positions[c[2]]);
    builder.SetAttributeValuesForFace(nrm, face, &mesh.normals[c[0]], &mesh.normals[c[1]], &mesh.normals[c[2]]);
    builder.SetAttributeValuesForFace(tex, face, &mesh.uvs[c[0]], &mesh.uvs[c[1]], &mesh.uvs[c[2]]);
  }
  std::unique_ptr<draco::Mesh> dm = builder.Finalize();
  if (!dm) throw std::runtime_error("draco mesh building failed");
  draco::Encoder encoder;
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits.position);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, bits.normal);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, bits.texcoord);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeMeshToBuffer(*dm, &buffer);
  if (!status.ok()) throw std::runtime_error("draco encoding failed: " + status.error_msg_string());
  const int view = add_view(buffer.data(), buffer.size());

  // The spec's accessors: count, type, min/max of the uncompressed data, and no bufferView.
  auto accessor = [&](const std::vector<float>& values, size_t components, const char* type) {
    const int a = add_accessor(-1, kFloat, values.size() / components, type);
    doc_["accessors"][static_cast<size_t>(a)]["min"] = bounds(values, components, false);
    doc_["accessors"][static_cast<size_t>(a)]["max"] = bounds(values, components, true);
    return a;
  };
  auto unique_id = [&](draco::GeometryAttribute::Type type) {
    return dm->attribute(dm->GetNamedAttributeId(type))->unique_id();
  };
  const nlohmann::json attributes = {{"POSITION", accessor(flatten(mesh.positions), 3, "VEC3")},
                                     {"NORMAL", accessor(flatten(mesh.normals), 3, "VEC3")},
                                     {"TEXCOORD_0", accessor(flatten(mesh.uvs), 2, "VEC2")}};
  const int indices = add_accessor(-1, kUnsignedInt, mesh.indices.size(), "SCALAR");
  const nlohmann::json draco_ext = {{"bufferView", view},
                                    {"attributes",
                                     {{"POSITION", unique_id(draco::GeometryAttribute::POSITION)},
                                      {"NORMAL", unique_id(draco::GeometryAttribute::NORMAL)},
                                      {"TEXCOORD_0", unique_id(draco::GeometryAttribute::TEX_COORD)}}}};
  doc_["meshes"].push_back(
      {{"name", name},
       {"primitives", nlohmann::json::array({{{"attributes", attributes},
                                              {"indices", indices},
                                              {"extensions", {{"KHR_draco_mesh_compression", draco_ext}}}}})}});
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    auto& list = doc_[key];
    if (!list.is_array()) list = nlohmann::json::array();
    if (std::find(list.begin(), list.end(), "KHR_draco_mesh_compression") == list.end())
      list.push_back("KHR_draco_mesh_compression");
  }
  return static_cast<int>(doc_["meshes"].size()) - 1;
}

int GltfWriter::add_node(nlohmann::json node) {
  doc_["nodes"].push_back(std::move(node));
  const int index = static_cast<int>(doc_["nodes"].size()) - 1;
  doc_["scenes"][0]["nodes"].push_back(index);
  return index;
}

void GltfWriter::write_gltf(const std::filesystem::path& path) const {
  nlohmann::json doc = doc_;
  const std::string bin_name = path.stem().string() + ".bin";
  doc["buffers"][0]["uri"] = bin_name;
  write_bytes(path.parent_path() / bin_name, std::string(bin_.begin(), bin_.end()));
  write_bytes(path, doc.dump(1));
}

void GltfWriter::write_glb(const std::filesystem::path& path) const {
  std::string json = doc_.dump();
  while (json.size() % 4) json += ' ';
  std::string bin(bin_.begin(), bin_.end());
  while (bin.size() % 4) bin += '\0';
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  const uint32_t total = static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size());
  const std::string glb = "glTF" + u32(2) + u32(total) + u32(static_cast<uint32_t>(json.size())) + "JSON" + json +
                          u32(static_cast<uint32_t>(bin.size())) + std::string("BIN\0", 4) + bin;
  write_bytes(path, glb);
}

}  // namespace rayfold::test
