#pragma once
// Test-only glTF writing: a procedural mesh and a small document builder that emits .gltf
// (with an external .bin) or .glb, optionally with KHR_draco_mesh_compression meshes, so the
// loader's tests need no binary fixtures.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

namespace rayfold::test {

struct TestMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;
  std::vector<uint32_t> indices;
};

// A torus around +Y with a seam of duplicated vertices, (rings+1)·(sides+1) vertices and
// 2·rings·sides triangles, with unit normals and uvs covering [0,1]².
TestMesh make_torus(int rings, int sides, float major_radius, float minor_radius);
// A square of side 2·half in the plane y = height, facing +Y, uvs over the unit square.
TestMesh make_level_quad(float half, float height);

struct DracoBits {
  int position = 14;
  int normal = 10;
  int texcoord = 12;
};

class GltfWriter {
 public:
  GltfWriter();

  nlohmann::json& doc() { return doc_; }

  // Appends bytes to the one binary buffer (4-byte aligned) as a new buffer view.
  int add_view(const void* data, size_t bytes);
  // An accessor; view < 0 leaves out bufferView (as Draco accessors must).
  int add_accessor(int view, int component_type, size_t count, const std::string& type);
  int add_mesh(const TestMesh& mesh, const std::string& name, bool with_uvs = true, bool with_normals = true);
  int add_draco_mesh(const TestMesh& mesh, const std::string& name, DracoBits bits = {});
  // Adds a node to scene 0's roots and returns its index.
  int add_node(nlohmann::json node);

  void write_gltf(const std::filesystem::path& path) const;  // buffer as <stem>.bin beside it
  void write_glb(const std::filesystem::path& path) const;

 private:
  nlohmann::json doc_;
  std::vector<uint8_t> bin_;
};

}  // namespace rayfold::test
