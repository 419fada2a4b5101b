#include "core/errors.hpp"

namespace cavern {

std::string located(const std::string& file, const std::string& where, const std::string& msg) {
  std::string s;
  if (!file.empty()) s += file + ": ";
  if (!where.empty()) s += where + ": ";
  return s + msg;
}

}  // namespace cavern
