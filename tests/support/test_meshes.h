#pragma once
// Procedural meshes the chart and capture tests share.

#include "engine/scene/scene.h"

namespace rayfold::test {

// Radius 0.5, height 1 around +Y; u = angle / 2π from +X towards +Z with the seam (u = 0 and
// u = 1 at the same, duplicated vertices) at +X, v along the height.
Mesh cylinder_mesh(int segments, int rings);

}  // namespace rayfold::test
