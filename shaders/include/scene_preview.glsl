// The preview raster's interface (scene_preview.vert, scene_preview.frag), mirrored by
// engine/gpu/scene_raster.cpp (the structs of the same names, with static_asserts on their
// layouts; kMaxLights through the generated shaders/constants.h). Each shader declares the
// blocks it reads.

const int kMaxLights = 8;

// scene_preview.vert's push constants: two matrices fill the 128 bytes a device must offer.
struct PreviewObject {
  mat4 clip_from_object;
  mat4 world_from_object;
};

// scene_preview.frag's uniform buffers (std140), bindings 0 and 1.
struct FrameUniforms {
  vec4 camera_position;
  vec4 light_position[kMaxLights];   // xyz, w = 1 for point lights, 0 for directional (xyz = direction to light)
  vec4 light_radiance[kMaxLights];   // rgb = colour × intensity
  ivec4 light_count;
  vec4 ambient;
};

struct MaterialUniforms {
  vec4 base_color;
  vec4 emissive;
  ivec4 has_texture;
};
