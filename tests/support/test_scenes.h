#pragma once
// Small scenes built in code for the renderer's tests: flat-shaded spheres and boxes, quads,
// materials by name of what they are, a look-at camera.

#include <string>

#include <glm/vec3.hpp>

#include "engine/scene/scene.h"

namespace rayfold::test {

// A UV sphere with per-face normals (no shared vertices): convex, and its shading normal is
// its geometric normal, so it never sees itself and a furnace's expected value is exact.
Mesh make_flat_sphere(float radius, int segments, int rings);
// An axis-aligned box with outward faces.
Mesh make_box(glm::vec3 lo, glm::vec3 hi);
// A quad in the plane z = 0 spanning [-half, half]², front face toward +z.
Mesh make_quad(float half_width, float half_height);

// Materials: Lambert only (ior 1 removes the specular lobe), black, emitter, mirror, glass.
Material lambert(glm::vec3 albedo);
Material emitter(glm::vec3 radiance, glm::vec3 albedo = glm::vec3(0.0f));
Material mirror(glm::vec3 reflectance = glm::vec3(1.0f));
Material glass(float ior = 1.5f);

// Adds a node with the given transform and an object on it; returns the object index.
int add_object(Scene& scene, const std::string& name, Mesh mesh, Material material,
               glm::mat4 transform = glm::mat4(1.0f));
// Adds a camera node at `eye` looking at `target` (+Y up); returns the camera index.
int add_camera(Scene& scene, glm::vec3 eye, glm::vec3 target, float yfov);
// Adds a point light (sphere_radius > 0: spherical); returns the light index.
int add_point_light(Scene& scene, glm::vec3 position, glm::vec3 intensity, float sphere_radius = 0.0f);
// A directional light of illuminance `lux` arriving from direction `towards_light`.
void add_directional_light(Scene& scene, glm::vec3 towards_light, float lux);

}  // namespace rayfold::test
