// The explored map through OctoMap. The only viewer file with OctoMap headers.
#include <octomap/OcTree.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "core/errors.hpp"
#include "viewer/assets.hpp"

namespace cavern::viewer {

MapLeaves load_octomap(const std::string& path, bool with_free) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": missing (OctoMap .bt)");
  {
    std::ifstream in(path, std::ios::binary);
    std::string first;
    std::getline(in, first);
    if (first.rfind("# Octomap OcTree binary file", 0) != 0)
      throw InputError(path +
                       ": expected a binary OctoMap file (header '# Octomap OcTree binary "
                       "file')");
  }
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(path)) throw InputError(path + ": corrupt OctoMap binary file");
  MapLeaves out;
  out.resolution = tree.getResolution();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const bool occ = tree.isNodeOccupied(*it);
    if (!occ && !with_free) continue;
    MapLeaves::Leaf l{float(it.getX()), float(it.getY()), float(it.getZ()), float(it.getSize())};
    (occ ? out.occupied : out.free_space).push_back(l);
  }
  return out;
}

}  // namespace cavern::viewer
