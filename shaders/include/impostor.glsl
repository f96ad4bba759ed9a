// The ray-impostor exit of environment-mapped rendering, which Impostor::exit_point
// (engine/scene/impostor.h) computes on the host; its shape codes mirror gpu::impostor_code.
const uint kImpostorBox = 0;        // a box of half sizes half_extent
const uint kImpostorEllipsoid = 1;  // an ellipsoid (or sphere) of semi-axes half_extent

// Where the ray from p along d (not zero) leaves the impostor of centre `center` and shape
// `shape`, from inside it; with no exit ahead, a point far along d, so the lookup is d's
// direction (a map at infinity).
vec3 impostor_exit(vec3 p, vec3 d, vec3 center, uint shape, vec3 half_extent) {
  vec3 o = p - center, h = half_extent;
  float t;
  if (shape == kImpostorBox) {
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
