#pragma once
// Pre-validation of KHR_draco_mesh_compression, run on the raw glTF before tinygltf sees it.
// tinygltf 2.7 decodes Draco while it parses meshes, indexes buffer views, accessors and decoded
// attributes without bounds checks and ignores decode failures, so a malformed reference or a
// Draco stream that decodes to something other than what the extension promises (a missing
// attribute id, too many components, more points than the index type holds) would crash it.
// This decodes every Draco stream itself first and refuses, as bad input, anything tinygltf
// could not handle safely. Internal to rayfold_scene (gltf_loader.cpp).

#include <cstddef>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rayfold::draco_check {

// The payload of a GLB's BIN chunk, empty when the file has none (or its container is broken in
// a way tinygltf reports itself). Throws bad_input when the chunk runs past the end of the file:
// tinygltf 2.7 bounds it without its 8-byte header and would read past the end of the bytes.
std::span<const std::byte> glb_bin_chunk(std::span<const std::byte> glb);

// External buffer files the check read, keyed by the path tinygltf opens them by; served to
// tinygltf through its FsCallbacks (see serve_files) so it decodes the very bytes checked.
using Files = std::map<std::string, std::vector<unsigned char>>;

struct Input {
  const nlohmann::json& doc;       // the document, an object
  bool binary = false;             // a .glb: buffers without a uri are its BIN chunk
  std::span<const std::byte> bin;  // glb_bin_chunk of the file
  std::string base_dir;            // where tinygltf looks for external files (then ".")
};

// Checks every primitive with KHR_draco_mesh_compression: its references (buffer view, buffer,
// indices and attribute accessors) are in range; its bytes can be found (GLB BIN chunk, data:
// URI or external file) and lie inside the buffer; the stream decodes to a triangle mesh; the
// indices accessor is an unsigned integer type wide enough for the decoded points and its count
// is the decoded corner count; every attribute id the extension lists exists in the decoded
// mesh with as many components as its accessor's type and as many points as its count, and
// every face corner and attribute mapping is in range. Throws bad_input naming the mesh;
// returns whether any primitive is Draco-compressed. External files read go into `files`.
bool check(const Input& input, Files& files);

}  // namespace rayfold::draco_check
