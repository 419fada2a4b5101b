// Mesh import through assimp. Only this file includes assimp headers.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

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

// assimp 5.2 can hang or read past the end on a truncated binary PLY: check the header and
// that the file holds at least the bytes its elements need (lists counted as triangles).
void check_ply(const std::string& path, uintmax_t file_size) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  if (!std::getline(f, line) || line.rfind("ply", 0) != 0) return;  // let assimp report it
  bool binary = false, have_format = false;
  struct Element {
    std::string name;
    uintmax_t count = 0;
    uintmax_t fixed = 0;  // bytes per item, lists at their minimum (3 entries)
  };
  std::vector<Element> elements;
  auto type_size = [](const std::string& t) -> int {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" ||
        t == "float32")
      return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  bool ended = false;
  while (std::getline(f, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      have_format = true;
      binary = fmt.rfind("binary", 0) == 0;
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls) throw InputError(path + ": malformed PLY header line \"" + line + "\"");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw InputError(path + ": PLY property before any element");
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it;
        const int a = type_size(ct), b = type_size(it);
        if (!a || !b) throw InputError(path + ": PLY list property with unknown type");
        elements.back().fixed += uintmax_t(a + 3 * b);
      } else {
        const int a = type_size(t);
        if (!a) throw InputError(path + ": PLY property of unknown type \"" + t + "\"");
        elements.back().fixed += uintmax_t(a);
      }
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw InputError(path + ": truncated PLY header (no end_header)");
  if (!have_format) throw InputError(path + ": PLY header has no format line");
  if (!binary) return;
  const auto data_start = uintmax_t(f.tellg());
  uintmax_t need = 0;
  for (const auto& e : elements) need += e.count * e.fixed;
  if (file_size < data_start + need)
    throw InputError(path + ": truncated binary PLY: its header declares at least " +
                     std::to_string(need) + " bytes of data, the file has " +
                     std::to_string(file_size - std::min(file_size, data_start)));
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

  if (lower_ext(path) == ".ply") check_ply(path, size);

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
