#include "engine/trace/embree_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "engine/core/error.h"

namespace rayfold {
namespace {

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unknown error";
}

}  // namespace

EmbreeDevice::EmbreeDevice(unsigned threads) {
  const std::string config = threads > 0 ? fmt::format("threads={}", threads) : std::string();
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_) throw internal_error("Embree: could not create a device ({})", error_name(rtcGetDeviceError(nullptr)));
  // Embree calls back from inside its C API, where an exception must not pass; the message is
  // kept and check() throws it once the call has returned.
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
}

EmbreeDevice::~EmbreeDevice() { rtcReleaseDevice(device_); }

void EmbreeDevice::on_error(void* self, RTCError code, const char* message) {
  auto* device = static_cast<EmbreeDevice*>(self);
  std::lock_guard lock(device->mutex_);
  if (device->pending_.empty()) device->pending_ = fmt::format("{}: {}", error_name(code), message ? message : "");
}

void EmbreeDevice::check(const char* what) const {
  std::string message;
  {
    std::lock_guard lock(mutex_);
    message.swap(pending_);
  }
  if (!message.empty()) throw internal_error("Embree: {} failed: {}", what, message);
}

float WorldMesh::triangle_area(size_t triangle) const {
  const glm::vec3& p0 = positions[indices[3 * triangle]];
  const glm::vec3& p1 = positions[indices[3 * triangle + 1]];
  const glm::vec3& p2 = positions[indices[3 * triangle + 2]];
  return 0.5f * glm::length(glm::cross(p1 - p0, p2 - p0));
}

EmbreeScene::EmbreeScene(const EmbreeDevice& device, const Scene& scene) {
  scene_ = rtcNewScene(device.handle());
  device.check("rtcNewScene");
  // Robust traversal keeps closed meshes watertight (no rays slipping between triangles), and
  // the high-quality build pays back over the millions of rays of a gold render.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);

  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  meshes_.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& object = scene.objects[i];
    const Mesh& mesh = object.mesh;
    WorldMesh& world = meshes_[i];
    const size_t vertex_count = mesh.positions.size();
    for (uint32_t index : mesh.indices)
      if (index >= vertex_count)
        throw bad_input("triangle index {} is out of range ({} vertices)", index, vertex_count).for_object(object.name);
    if (!mesh.normals.empty() && mesh.normals.size() != vertex_count)
      throw bad_input("the mesh has {} normals for {} vertices", mesh.normals.size(), vertex_count)
          .for_object(object.name);
    if (!mesh.uvs.empty() && mesh.uvs.size() != vertex_count)
      throw bad_input("the mesh has {} texture coordinates for {} vertices", mesh.uvs.size(), vertex_count)
          .for_object(object.name);

    const glm::mat4 to_world = scene.object_to_world(object);
    const glm::mat3 linear(to_world);
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
    world.mirrored = glm::determinant(linear) < 0.0f;
    world.positions.resize(vertex_count);
    for (size_t v = 0; v < vertex_count; ++v) {
      world.positions[v] = glm::vec3(to_world * glm::vec4(mesh.positions[v], 1.0f));
      lo = glm::min(lo, world.positions[v]);
      hi = glm::max(hi, world.positions[v]);
    }
    world.normals.resize(mesh.normals.size());
    for (size_t v = 0; v < mesh.normals.size(); ++v) {
      const glm::vec3 n = normal_matrix * mesh.normals[v];
      const float length = glm::length(n);
      world.normals[v] = length > 0.0f ? n / length : glm::vec3(0.0f);
    }
    world.uvs = mesh.uvs;
    world.indices.assign(mesh.indices.begin(),
                         mesh.indices.end() - static_cast<std::ptrdiff_t>(mesh.indices.size() % 3));
    world.face_normals.resize(world.triangle_count());
    for (size_t t = 0; t < world.triangle_count(); ++t) {
      const glm::vec3& p0 = world.positions[world.indices[3 * t]];
      const glm::vec3 n =
          glm::cross(world.positions[world.indices[3 * t + 1]] - p0, world.positions[world.indices[3 * t + 2]] - p0);
      const float length = glm::length(n);
      // A degenerate triangle gets any unit vector: rays hit it with zero probability.
      world.face_normals[t] = length > 0.0f ? (world.mirrored ? -n : n) / length : glm::vec3(0.0f, 0.0f, 1.0f);
    }
    if (world.triangle_count() == 0) continue;
    if (!world.uvs.empty()) {
      world.uv_per_length.resize(world.triangle_count());
      for (size_t t = 0; t < world.triangle_count(); ++t) {
        const glm::vec2 a = world.uvs[world.indices[3 * t]], b = world.uvs[world.indices[3 * t + 1]],
                        c = world.uvs[world.indices[3 * t + 2]];
        const glm::vec2 e1 = b - a, e2 = c - a;
        const float uv_area = 0.5f * std::abs(e1.x * e2.y - e1.y * e2.x);
        const float area = world.triangle_area(t);
        world.uv_per_length[t] = area > 0.0f ? std::sqrt(uv_area / area) : 0.0f;
      }
    }

    RTCGeometry geometry = rtcNewGeometry(device.handle(), RTC_GEOMETRY_TYPE_TRIANGLE);
    device.check("rtcNewGeometry");
    // Embree's own buffers (not shared ones) carry the padding its SIMD loads need.
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), vertex_count));
    auto* triangles =
        static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                       3 * sizeof(uint32_t), world.triangle_count()));
    if (!vertices || !triangles) {
      rtcReleaseGeometry(geometry);
      device.check("rtcSetNewGeometryBuffer");
      throw internal_error("Embree: rtcSetNewGeometryBuffer returned no buffer").for_object(object.name);
    }
    std::memcpy(vertices, world.positions.data(), vertex_count * sizeof(glm::vec3));
    std::memcpy(triangles, world.indices.data(), world.indices.size() * sizeof(uint32_t));
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(scene_, geometry, static_cast<unsigned>(i));
    rtcReleaseGeometry(geometry);  // the scene holds it now
    try {
      device.check("attaching a geometry");
    } catch (Error& e) {
      throw e.for_object(object.name);
    }
  }
  rtcCommitScene(scene_);
  device.check("rtcCommitScene");
  if (lo.x <= hi.x) {
    bounds_center_ = 0.5f * (lo + hi);
    bounds_radius_ = 0.5f * glm::length(hi - lo);
  }
}

EmbreeScene::~EmbreeScene() { rtcReleaseScene(scene_); }

RTCRayHit embree_ray_hit(const Ray& ray) {
  RTCRayHit rh{};
  rh.ray.org_x = ray.origin.x;
  rh.ray.org_y = ray.origin.y;
  rh.ray.org_z = ray.origin.z;
  rh.ray.tnear = ray.tnear;
  rh.ray.dir_x = ray.direction.x;
  rh.ray.dir_y = ray.direction.y;
  rh.ray.dir_z = ray.direction.z;
  rh.ray.time = 0.0f;
  rh.ray.tfar = ray.tfar;
  rh.ray.mask = ~0u;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

Hit EmbreeScene::intersect(const Ray& ray, RayCoherence coherence) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherence == RayCoherence::Coherent) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  RTCRayHit rh = embree_ray_hit(ray);
  rtcIntersect1(scene_, &context, &rh);
  Hit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.object = static_cast<int>(rh.hit.geomID);
  hit.primitive = static_cast<int>(rh.hit.primID);
  hit.t = rh.ray.tfar;
  hit.u = rh.hit.u;
  hit.v = rh.hit.v;
  return hit;
}

bool EmbreeScene::occluded(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay r = embree_ray_hit(ray).ray;
  rtcOccluded1(scene_, &context, &r);
  return r.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

SurfacePoint EmbreeScene::surface_point(const Hit& hit) const {
  return surface_point(hit.object, hit.primitive, hit.u, hit.v);
}

SurfacePoint EmbreeScene::surface_point(int object, int primitive, float b1, float b2) const {
  const WorldMesh& mesh = meshes_[static_cast<size_t>(object)];
  const size_t tri = static_cast<size_t>(primitive);
  const uint32_t i0 = mesh.indices[3 * tri], i1 = mesh.indices[3 * tri + 1], i2 = mesh.indices[3 * tri + 2];
  const float b0 = 1.0f - b1 - b2;
  SurfacePoint s;
  s.object = object;
  s.primitive = primitive;
  // Interpolating the vertices (rather than origin + t·direction) puts the point on the
  // triangle's plane to rounding, which keeps the self-intersection offset small.
  s.position = b0 * mesh.positions[i0] + b1 * mesh.positions[i1] + b2 * mesh.positions[i2];
  s.geometric_normal = mesh.triangle_normal(tri);
  s.shading_normal = s.geometric_normal;
  if (!mesh.normals.empty()) {
    const glm::vec3 n = b0 * mesh.normals[i0] + b1 * mesh.normals[i1] + b2 * mesh.normals[i2];
    const float length = glm::length(n);
    if (length > 1e-6f) s.shading_normal = n / length;
  }
  if (!mesh.uvs.empty()) {
    s.uv = b0 * mesh.uvs[i0] + b1 * mesh.uvs[i1] + b2 * mesh.uvs[i2];
    s.uv_per_length = mesh.uv_per_length[tri];
  }
  return s;
}

}  // namespace rayfold
