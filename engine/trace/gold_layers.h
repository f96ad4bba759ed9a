#pragma once
// The gold-standard image of one parameter sample, split into the layers texture inference
// consumes (docs/layers.md; docs/design.md, "Gold rendering and segmentation"), and its file,
// DIR/samples/<i>/gold.exr. Everything is at display resolution, already filtered by the
// PixelFilter:
//   coverage  = G∗mask_o          (fraction of the pixel's filtered samples that hit o first)
//   diffuse   = G∗(mask_o·L_diffuse), specular = G∗(mask_o·L_specular)
// so segmentation is a division, and combined = Σ_o (diffuse_o + specular_o) + background.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/image/image.h"

namespace rayfold {

struct ObjectLayers {
  std::string name;  // the scene object's name
  Image coverage;    // coverage in every channel (R = G = B = A)
  Image diffuse;     // radiance from the first diffuse interaction (view-independent)
  Image specular;    // everything else that reached the eye via this object
};

struct GoldLayers {
  int width = 0;
  int height = 0;
  Image combined;    // the whole image, alpha = 1
  Image background;  // radiance of primary rays that hit no object (e.g. an environment)
  std::vector<ObjectLayers> objects;
  std::map<std::string, std::string> attributes;  // provenance: renderer, settings, key

  const ObjectLayers* find(const std::string& object) const;
};

// Single-part EXR, channels <object>.coverage.Y, <object>.diffuse.{R,G,B},
// <object>.specular.{R,G,B}, combined.{R,G,B,A}, background.{R,G,B}; header attribute
// rayfold/objects lists the object names (JSON), rayfold/layers_version = 1.
void write_gold_layers(const std::filesystem::path& path, const GoldLayers& layers);
GoldLayers read_gold_layers(const std::filesystem::path& path);  // bad input if malformed

}  // namespace rayfold
