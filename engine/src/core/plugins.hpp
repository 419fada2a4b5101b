// Finding, checking and instantiating plugins (DESIGN.md §Plugins).
#ifndef CAVERN_CORE_PLUGINS_HPP
#define CAVERN_CORE_PLUGINS_HPP

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cavern/plugin_abi.h"
#include "core/json_io.hpp"

namespace cavern {

const char* kind_name(uint32_t kind);
std::optional<uint32_t> kind_from_name(const std::string& name);

// An accepted plugin library. The dlopen handle is shared by every instance made from it
// and closed only when the last one is gone.
struct PluginLibrary {
  std::string path;
  std::shared_ptr<void> handle;
  const cavern_descriptor* desc = nullptr;
  std::string name() const { return desc->name; }
  uint32_t kind() const { return desc->kind; }
};

// Opens one library and runs the handshake. On rejection returns nullopt and a one-line
// reason naming the file and what differed.
std::optional<PluginLibrary> open_plugin(const std::string& path, std::string* reason);

// One created plugin object: destroyed through the plugin's own destroy(), before its library.
class PluginInstance {
 public:
  PluginInstance() = default;
  PluginInstance(PluginLibrary lib, void* self) : lib_(std::move(lib)), self_(self) {}
  PluginInstance(PluginInstance&& o) noexcept { *this = std::move(o); }
  PluginInstance& operator=(PluginInstance&& o) noexcept;
  PluginInstance(const PluginInstance&) = delete;
  PluginInstance& operator=(const PluginInstance&) = delete;
  ~PluginInstance() { reset(); }
  void reset();

  void* self() const { return self_; }
  const PluginLibrary& library() const { return lib_; }
  template <class VT>
  const VT* vtable() const {
    return static_cast<const VT*>(lib_.desc->vtable);
  }
  const char* last_error() const;

 private:
  PluginLibrary lib_;
  void* self_ = nullptr;
};

// The plugins visible from a search path: the build's (or install's) plugin folder, then
// CAVERN_PLUGIN_PATH (colon-separated), then the scenario's plugin_path. The first library
// providing a (kind, name) wins.
class PluginRegistry {
 public:
  explicit PluginRegistry(const std::vector<std::string>& extra_dirs = {});

  // Folders searched, in order.
  const std::vector<std::string>& dirs() const { return dirs_; }
  const std::vector<PluginLibrary>& plugins() const { return plugins_; }
  // Libraries that failed the handshake, with one-line reasons.
  const std::vector<std::string>& rejected() const { return rejected_; }

  // Throws InputError "<where>: no <kind> plugin named 'x' (available: ...)".
  const PluginLibrary& find(uint32_t kind, const std::string& name, const std::string& where) const;

  // Creates an instance of the plugin named in the scenario section at `section_ptr`
  // (e.g. "/filters/1"); on failure throws InputError "file: /filters/1/params/key: ...".
  PluginInstance create(uint32_t kind, const std::string& name, const Json& params,
                        const cavern_host* host, const std::string& file,
                        const std::string& section_ptr) const;

  // The default folders before CAVERN_PLUGIN_PATH.
  static std::vector<std::string> default_dirs();

 private:
  void scan(const std::string& dir);
  std::vector<std::string> dirs_;
  std::vector<PluginLibrary> plugins_;
  std::vector<std::string> rejected_;
};

}  // namespace cavern

#endif  // CAVERN_CORE_PLUGINS_HPP
