#pragma once
// How a glTF file's `uri` names external bytes, resolved the way tinygltf resolves it, so the
// Draco check and the GLB packing read the very files tinygltf would. Internal to rayfold_scene.

#include <string>

namespace rayfold {

// The path of the file a (non-data:) `uri` names: percent-decoded, looked up beside the glTF
// file (`base_dir`) and then in the working directory. Empty when neither has it.
std::string find_external_file(const std::string& uri, const std::string& base_dir);

}  // namespace rayfold
