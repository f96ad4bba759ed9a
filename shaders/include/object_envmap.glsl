// Environment-mapped rendering's uniforms (object_envmap.vert/.frag), mirrored by
// gpu::EnvironmentTexgen (engine/gpu/object_raster.h, which static_asserts its size and offsets
// against this std140 layout), and the ray-impostor exit, which Impostor::exit_point
// (engine/scene/impostor.h) computes on the host.
const uint kImpostorBox = 0;        // impostor.w: a box of half sizes half_extent
const uint kImpostorEllipsoid = 1;  // an ellipsoid (or sphere) of semi-axes half_extent
layout(std140, binding = 1) uniform Texgen {
  mat4 world_from_object;  // offset 0
  vec4 normal_row0;        // offset 64: world normal = (dot(normal_row_i.xyz, n))
  vec4 normal_row1;        // offset 80
  vec4 normal_row2;        // offset 96
  vec4 eye;                // offset 112: xyz, the viewpoint in world space
  vec4 impostor;           // offset 128: xyz its centre, w its shape
  vec4 half_extent;        // offset 144: xyz; w the MIP bias of the lookup (glossy reflectors)
  vec4 origin;             // offset 160: xyz, the cube map's origin
} texgen;                  // 176 bytes

// Where the ray from p along d (not zero) leaves the impostor, from inside it; with no exit
// ahead, a point far along d, so the lookup is d's direction (a map at infinity).
vec3 impostor_exit(vec3 p, vec3 d) {
  vec3 o = p - texgen.impostor.xyz, h = texgen.half_extent.xyz;
  float t;
  if (uint(texgen.impostor.w) == kImpostorBox) {
    t = 3.0e38;
    for (int k = 0; k < 3; ++k)
      if (d[k] != 0.0) t = min(t, ((d[k] > 0.0 ? h[k] : -h[k]) - o[k]) / d[k]);
    if (!(t > 0.0) || t >= 3.0e38) return p + 1.0e6 * d;
  } else {
    vec3 os = o / h, ds = d / h;
    float a = dot(ds, ds), b = dot(os, ds), c = dot(os, os) - 1.0;
    float discriminant = b * b - a * c;
    if (discriminant < 0.0) return p + 1.0e6 * d;
    t = (-b + sqrt(discriminant)) / a;
    if (!(t > 0.0)) return p + 1.0e6 * d;
  }
  return p + t * d;
}
