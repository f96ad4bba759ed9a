#pragma once
// The scene as one self-contained glTF binary (.glb), the form a compiled pack stores so the
// player needs no side-car files. A .glb is kept byte for byte; a .gltf is repacked losslessly:
// its JSON stays as written (key order and values) except for the buffer and image references,
// every buffer (a data: URI or a side-car file) is laid into the one BIN chunk at an 8-byte
// aligned offset (so every accessor keeps its alignment and every buffer view its bytes), and
// every image given by a uri (a data: URI or a file, PNG or JPEG) is appended there as a buffer
// view with its MIME type.

#include <cstddef>
#include <filesystem>
#include <vector>

namespace rayfold {

// Throws a bad-input Error naming the file and the buffer or image that cannot be read.
std::vector<std::byte> scene_as_glb(const std::filesystem::path& scene);

}  // namespace rayfold
