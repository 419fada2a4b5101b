// The world mesh through assimp. The only viewer file with assimp headers.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>

#include "core/errors.hpp"
#include "viewer/assets.hpp"

namespace cavern::viewer {
namespace {

void collect(const aiScene* sc, const aiNode* node, const aiMatrix4x4& parent, TriMesh& out) {
  const aiMatrix4x4 m = parent * node->mTransformation;
  const bool identity = m.IsIdentity();
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* mesh = sc->mMeshes[node->mMeshes[k]];
    if (!mesh || !mesh->mVertices) continue;
    const size_t base = out.vertices.size() / 3;
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      aiVector3D p = mesh->mVertices[v];
      if (!identity) p = m * p;
      out.vertices.insert(out.vertices.end(), {p.x, p.y, p.z});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3) continue;
      bool ok = true;
      for (unsigned i = 0; i < face.mNumIndices; ++i)
        ok = ok && face.mIndices[i] < mesh->mNumVertices;
      if (!ok) continue;
      for (unsigned i = 1; i + 1 < face.mNumIndices; ++i)
        out.indices.insert(out.indices.end(),
                           {uint32_t(base + face.mIndices[0]), uint32_t(base + face.mIndices[i]),
                            uint32_t(base + face.mIndices[i + 1])});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) collect(sc, node->mChildren[c], m, out);
}

}  // namespace

TriMesh load_mesh(const std::string& path, const P3& t, const P3& rpy_deg, double scale) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": mesh file does not exist");
  if (std::filesystem::file_size(path, ec) == 0) throw InputError(path + ": mesh file is empty");
  Assimp::Importer imp;
  // No post-processing: a cave PLY already shares its vertices (FACTS.md: ~0.3 s for 1 M).
  const aiScene* sc = imp.ReadFile(path, 0);
  if (!sc || !sc->mRootNode)
    throw InputError(path + ": cannot read mesh: " + std::string(imp.GetErrorString()));
  TriMesh m;
  collect(sc, sc->mRootNode, aiMatrix4x4(), m);
  if (m.indices.empty()) throw InputError(path + ": mesh has no triangles");
  constexpr double kDeg = 3.14159265358979323846 / 180;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy_deg[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rpy_deg[1] * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rpy_deg[0] * kDeg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const bool ident = R.isIdentity(0) && scale == 1 && t[0] == 0 && t[1] == 0 && t[2] == 0;
  if (!ident) {
    for (size_t i = 0; i < m.vertices.size(); i += 3) {
      Eigen::Vector3d v(m.vertices[i], m.vertices[i + 1], m.vertices[i + 2]);
      v = Eigen::Vector3d(t[0], t[1], t[2]) + R * (scale * v);
      for (int a = 0; a < 3; ++a) m.vertices[i + size_t(a)] = float(v[a]);
    }
    // A mirroring scale flips the winding: keep "front faces the free space".
    if (scale < 0)
      for (size_t i = 0; i < m.indices.size(); i += 3)
        std::swap(m.indices[i + 1], m.indices[i + 2]);
  }
  return m;
}

double signed_volume(const TriMesh& m) {
  double v = 0;
  for (size_t i = 0; i < m.indices.size(); i += 3) {
    const float* a = &m.vertices[3 * size_t(m.indices[i])];
    const float* b = &m.vertices[3 * size_t(m.indices[i + 1])];
    const float* c = &m.vertices[3 * size_t(m.indices[i + 2])];
    const Eigen::Vector3d A(a[0], a[1], a[2]), B(b[0], b[1], b[2]), C(c[0], c[1], c[2]);
    v += A.dot(B.cross(C)) / 6;
  }
  return v;
}

}  // namespace cavern::viewer
