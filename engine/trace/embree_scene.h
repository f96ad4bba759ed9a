#pragma once
// Embree 3 behind RAII: a device whose errors become Rayfold errors, and the posed scene as one
// Embree scene with a triangle geometry per object (geomID = object index), in world space.
// Shading data (normals, texture coordinates) stays here, next to the positions Embree got,
// so a hit turns into a surface point without going back to the Scene.

#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/scene/scene.h"

namespace rayfold {

class EmbreeDevice {
 public:
  // threads == 0: Embree's own choice (all cores) for building acceleration structures.
  explicit EmbreeDevice(unsigned threads = 0);
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice handle() const { return device_; }
  // Throws an internal Error if Embree reported one since the last check; `what` says which
  // call it was.
  void check(const char* what) const;

 private:
  static void on_error(void* self, RTCError code, const char* message);

  RTCDevice device_ = nullptr;
  mutable std::mutex mutex_;
  mutable std::string pending_;  // the first unreported error message
};

struct Ray {
  glm::vec3 origin{0.0f};
  glm::vec3 direction{0.0f, 0.0f, -1.0f};  // not necessarily unit: t is in its units
  float tnear = 0.0f;
  float tfar = std::numeric_limits<float>::infinity();
};

// What Embree reports for the closest hit; object < 0 means the ray escaped.
struct Hit {
  int object = -1;
  int primitive = -1;
  float t = std::numeric_limits<float>::infinity();
  float u = 0.0f;  // barycentrics as Embree defines them: p = (1-u-v)·p0 + u·p1 + v·p2
  float v = 0.0f;

  bool found() const { return object >= 0; }
};

// A hit turned into a surface point, everything in world space.
struct SurfacePoint {
  int object = -1;
  int primitive = -1;
  glm::vec3 position{0.0f};
  glm::vec3 geometric_normal{0.0f};  // unit, on the glTF front side (counter-clockwise winding)
  glm::vec3 shading_normal{0.0f};    // unit, interpolated vertex normal (geometric if none)
  glm::vec2 uv{0.0f};                // TEXCOORD_0, glTF convention
  float uv_per_length = 0.0f;        // texture-coordinate units per world unit on this triangle
};

// One object's triangles in world space.
struct WorldMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // empty when the mesh has none
  std::vector<glm::vec2> uvs;      // empty when the mesh has none
  std::vector<uint32_t> indices;
  std::vector<glm::vec3> face_normals;  // per triangle: unit, on the glTF front side
  std::vector<float> uv_per_length;     // per triangle: √(uv area / world area); empty without uvs
  bool mirrored = false;                // the transform flips handedness, so world winding is clockwise

  size_t triangle_count() const { return indices.size() / 3; }
  float triangle_area(size_t triangle) const;
  glm::vec3 triangle_normal(size_t triangle) const { return face_normals[triangle]; }
};

// How the rays of one call relate, which Embree uses to pick its traversal.
enum class RayCoherence { Coherent, Incoherent };

// An Embree ray-hit record for `ray`, with no hit yet: what rtcIntersect1 takes.
RTCRayHit embree_ray_hit(const Ray& ray);

class EmbreeScene {
 public:
  // Builds the scene as `scene` is posed now (Node::world). Objects without triangles get no
  // geometry; their IDs stay reserved so geomID is always the object index.
  EmbreeScene(const EmbreeDevice& device, const Scene& scene);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene handle() const { return scene_; }

  Hit intersect(const Ray& ray, RayCoherence coherence = RayCoherence::Incoherent) const;
  bool occluded(const Ray& ray) const;  // anything in [tnear, tfar]?

  SurfacePoint surface_point(const Hit& hit) const;
  // The surface point at barycentrics (b1, b2) of a triangle, as if a ray had hit it there.
  SurfacePoint surface_point(int object, int primitive, float b1, float b2) const;

  const WorldMesh& mesh(int object) const { return meshes_[static_cast<size_t>(object)]; }
  size_t object_count() const { return meshes_.size(); }
  // A sphere around every triangle (for directional lights' power); radius 0 when empty.
  glm::vec3 bounds_center() const { return bounds_center_; }
  float bounds_radius() const { return bounds_radius_; }

 private:
  RTCScene scene_ = nullptr;
  std::vector<WorldMesh> meshes_;
  glm::vec3 bounds_center_{0.0f};
  float bounds_radius_ = 0.0f;
};

}  // namespace rayfold
