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

// What a reflector's environment maps are inferred from (version 2): the light its reflection
// lobe gathers, with the Fresnel factor that scales it taken out, premultiplied by coverage:
//   fresnel = G∗(mask_o·F),  local = G∗(mask_o·L_local) with A = G∗(mask_o·[first hit local]),
//   distant = G∗(mask_o·L_distant)
// where a reflected ray's first hit is local when it is the reflector itself or one of its near
// objects, and L_distant is what the ray meets once it continues through local hits. So per
// camera sample the incident light is local + (1 − A)·distant, and specular ≈ F·incident.
struct ReflectionLayers {
  std::string object;  // the reflector, one of GoldLayers::objects
  Image fresnel;
  Image local;  // empty where the split is unavailable (imports): all incident light is distant
  Image distant;
};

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
  std::vector<ReflectionLayers> reflections;      // version 2: the reflectors', in the objects' order
  std::map<std::string, std::string> attributes;  // provenance: renderer, settings, key

  const ObjectLayers* find(const std::string& object) const;
  const ReflectionLayers* find_reflection(const std::string& object) const;
};

// Single-part EXR, channels <object>.coverage.Y, <object>.diffuse.{R,G,B},
// <object>.specular.{R,G,B}, combined.{R,G,B,A}, background.{R,G,B}; header attribute
// rayfold/objects lists the object names (JSON). Version 1 has nothing else; version 2, written
// whenever an object has reflection layers, adds <reflector>.fresnel.{R,G,B},
// <reflector>.local.{R,G,B,A} and <reflector>.distant.{R,G,B} for the objects that
// rayfold/reflectors lists, and rayfold/reflection_split (`local+distant`, or `distant` when
// no reflector has a local layer).
void write_gold_layers(const std::filesystem::path& path, const GoldLayers& layers);
GoldLayers read_gold_layers(const std::filesystem::path& path);  // versions 1 and 2; bad input if malformed

}  // namespace rayfold
