// Loading the world mesh (assimp, in mesh_load.cpp) and the explored OctoMap (octomap_load.cpp).
#ifndef CAVERN_VIEWER_ASSETS_HPP
#define CAVERN_VIEWER_ASSETS_HPP

#include <string>
#include <vector>

#include "viewer/render.hpp"
#include "viewer/run_data.hpp"

namespace cavern::viewer {

// Reads a mesh through assimp (PLY, OBJ, STL, ...) and places it with the scenario transform
// v_world = translation + Rz(yaw) Ry(pitch) Rx(roll) * (scale * v). Throws InputError.
TriMesh load_mesh(const std::string& path, const P3& translation, const P3& rpy_deg, double scale);

// Signed volume of a mesh (negative for a cave whose normals point into the free space);
// with the mesh's bounding-box volume, to decide whether the mesh is closed and oriented.
double signed_volume(const TriMesh& m);

// Leaves of an OctoMap (.bt): centre and edge length.
struct MapLeaves {
  struct Leaf {
    float x, y, z, size;
  };
  std::vector<Leaf> occupied, free_space;
  double resolution = 0;
};
// Reads map.bt; throws InputError naming the file when it is not a binary OctoMap.
MapLeaves load_octomap(const std::string& path, bool with_free);

}  // namespace cavern::viewer

#endif
