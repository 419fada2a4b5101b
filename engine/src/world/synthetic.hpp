// Small synthetic meshes for tests and benchmarks, and plain mesh writers.
#ifndef CAVERN_WORLD_SYNTHETIC_HPP
#define CAVERN_WORLD_SYNTHETIC_HPP

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace cavern::synthetic {

struct Mesh {
  std::vector<double> vertices;  // 3 per vertex
  std::vector<int32_t> indices;  // 3 per triangle
  size_t triangles() const { return indices.size() / 3; }
};

// Axis-aligned box [lo, hi], each face split into n x n quads (2 triangles each).
Mesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n = 1);
// Icosphere of the given radius around centre, `subdivisions` times refined (20 * 4^s faces).
Mesh icosphere(const Eigen::Vector3d& centre, double radius, int subdivisions);
// A closed, winding tube with a noisy wall: about `triangles` triangles, `length` m long,
// mean radius `radius`, deterministic in `seed`. A stand-in for a big cave.
Mesh noisy_tube(size_t triangles, double length, double radius, uint64_t seed);
// The tube's centreline point at arc parameter s in [0, 1] (for placing a sensor inside).
Eigen::Vector3d noisy_tube_centre(double length, double s);
void append(Mesh& to, const Mesh& from);

// Writers (throw std::runtime_error on I/O errors).
void write_ply_binary(const Mesh& m, const std::string& path);
void write_ply_ascii(const Mesh& m, const std::string& path);
void write_obj(const Mesh& m, const std::string& path);
void write_stl_ascii(const Mesh& m, const std::string& path);

}  // namespace cavern::synthetic

#endif  // CAVERN_WORLD_SYNTHETIC_HPP
