// Mesh import through assimp. Only this file includes assimp headers.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "core/errors.hpp"
#include "world/world_internal.hpp"

namespace cavern::world_detail {
namespace {

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, TriMesh& out,
             size_t& nonfinite) {
  const aiMatrix4x4 m = parent * node->mTransformation;
  const bool identity = m.IsIdentity();
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[k]];
    if (!mesh || !mesh->mVertices) continue;
    const size_t base = out.vertices.size() / 3;
    out.vertices.reserve(out.vertices.size() + 3 * size_t(mesh->mNumVertices));
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      aiVector3D p = mesh->mVertices[v];
      if (!identity) p = m * p;
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) ++nonfinite;
      out.vertices.push_back(p.x);
      out.vertices.push_back(p.y);
      out.vertices.push_back(p.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3 || !face.mIndices) continue;  // points and lines
      bool ok = true;
      for (unsigned i = 0; i < face.mNumIndices; ++i)
        ok = ok && face.mIndices[i] < mesh->mNumVertices;
      if (!ok) continue;
      // Fan triangulation of polygons (PLY is read without post-processing).
      for (unsigned i = 1; i + 1 < face.mNumIndices; ++i) {
        out.indices.push_back(static_cast<int32_t>(base + face.mIndices[0]));
        out.indices.push_back(static_cast<int32_t>(base + face.mIndices[i]));
        out.indices.push_back(static_cast<int32_t>(base + face.mIndices[i + 1]));
      }
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], m, out, nonfinite);
}

}  // namespace

TriMesh read_mesh_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": mesh file does not exist");
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, not a mesh file");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(path + ": cannot open mesh file for reading");
  }
  const auto size = fs::file_size(path, ec);
  if (ec) throw InputError(path + ": cannot read mesh file: " + ec.message());
  if (size == 0) throw InputError(path + ": mesh file is empty (0 bytes)");

  Assimp::Importer importer;
  // Only triangles matter: drop everything else the importers might build.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // PLY: no post-processing (vertices are already shared; FACTS.md). Other formats: join
  // identical vertices so that OBJ/STL do not triple the vertex count.
  const std::string ext = lower_ext(path);
  unsigned flags = 0;
  if (ext != ".ply") flags = aiProcess_JoinIdenticalVertices;
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(path, flags);
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot read mesh: " + e.what());
  }
  if (!scene) {
    std::string why = importer.GetErrorString();
    while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
    for (char& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    throw InputError(path + ": cannot read mesh (assimp: " + (why.empty() ? "unknown error" : why) +
                     ")");
  }
  if (!scene->mRootNode || scene->mNumMeshes == 0)
    throw InputError(path + ": mesh file contains no meshes");
  TriMesh out;
  size_t nonfinite = 0;
  collect(scene, scene->mRootNode, aiMatrix4x4(), out, nonfinite);
  if (nonfinite)
    throw InputError(path + ": mesh has " + std::to_string(nonfinite) + " non-finite vertices");
  if (out.indices.empty()) throw InputError(path + ": mesh has no triangles");
  return out;
}

}  // namespace cavern::world_detail
