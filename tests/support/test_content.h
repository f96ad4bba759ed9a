#pragma once
// A tiny compiled pack of the demo scene (64×48, 4 views × 2 light positions, one block of 4×2
// per grid), built once by `rayfold-compile all` into build/test-cache/player and shared by the
// player tests; rebuilt whenever the compiler, its shaders or the space change. Test processes
// that ctest runs in parallel take a file lock around the build.

#include <filesystem>
#include <string>

namespace rayfold::test {

struct TestContent {
  std::filesystem::path pack;   // content.rfpack
  std::filesystem::path space;  // space.json
  std::filesystem::path work;   // the work directory (gold frames, inferred textures)
};

// The pack, building it first if needed; an empty pack path and the compiler's output in
// `*error` if the build failed.
TestContent test_content(std::string* error);

}  // namespace rayfold::test
