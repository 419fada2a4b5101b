#include "core/plugins.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/errors.hpp"

namespace cavern {
namespace fs = std::filesystem;

const char* kind_name(uint32_t kind) {
  switch (kind) {
    case CAVERN_KIND_VEHICLE:
      return "vehicle";
    case CAVERN_KIND_BACKUP:
      return "backup";
    case CAVERN_KIND_FILTER:
      return "filter";
    case CAVERN_KIND_PLANNER:
      return "planner";
  }
  return "unknown";
}

std::optional<uint32_t> kind_from_name(const std::string& name) {
  for (uint32_t k = CAVERN_KIND_VEHICLE; k <= CAVERN_KIND_PLANNER; ++k)
    if (name == kind_name(k)) return k;
  return std::nullopt;
}

namespace {

// The size each kind's vtable must have, and whether its required hooks are present.
// The vehicle, backup and planner vtables grew by appended optional members: their earlier
// sizes are accepted too, and the members beyond a plugin's vtable_size are absent (readers
// use CAVERN_VTABLE_HAS).
bool check_vtable(const cavern_descriptor* d, std::string* why) {
  if (!d->vtable) {
    *why = "descriptor has no vtable";
    return false;
  }
  uint32_t got = *static_cast<const uint32_t*>(d->vtable);
  size_t want = 0;
  std::string older;  // accepted earlier sizes, for the message
  bool hooks = false;
  switch (d->kind) {
    case CAVERN_KIND_VEHICLE: {
      want = sizeof(cavern_vehicle_vtable);
      older = " or " + std::to_string(CAVERN_VEHICLE_VTABLE_SIZE_1_0) + " or " +
              std::to_string(CAVERN_VEHICLE_VTABLE_SIZE_1_1);
      if (got == CAVERN_VEHICLE_VTABLE_SIZE_1_0 || got == CAVERN_VEHICLE_VTABLE_SIZE_1_1)
        want = got;
      // Only members below CAVERN_VEHICLE_VTABLE_SIZE_1_0 are read here.
      auto* v = static_cast<const cavern_vehicle_vtable*>(d->vtable);
      hooks = got == want && v->info && v->dynamics && v->dynamics_interval && v->controller &&
              v->hover_state && v->kinematics && v->kinematics_interval && v->last_error;
      break;
    }
    case CAVERN_KIND_BACKUP: {
      want = sizeof(cavern_backup_vtable);
      older = " or " + std::to_string(CAVERN_BACKUP_VTABLE_SIZE_1_0);
      if (got == CAVERN_BACKUP_VTABLE_SIZE_1_0) want = got;
      // Only members below CAVERN_BACKUP_VTABLE_SIZE_1_0 are read here.
      auto* v = static_cast<const cavern_backup_vtable*>(d->vtable);
      hooks = got == want && v->velocity && v->backup_set && v->last_error;
      break;
    }
    case CAVERN_KIND_FILTER: {
      want = sizeof(cavern_filter_vtable);
      auto* v = static_cast<const cavern_filter_vtable*>(d->vtable);
      hooks = got == want && v->filter && v->last_error;
      break;
    }
    case CAVERN_KIND_PLANNER: {
      want = sizeof(cavern_planner_vtable);
      older = " or " + std::to_string(CAVERN_PLANNER_VTABLE_SIZE_1_0);
      if (got == CAVERN_PLANNER_VTABLE_SIZE_1_0) want = got;
      // Only members below CAVERN_PLANNER_VTABLE_SIZE_1_0 are read here.
      auto* v = static_cast<const cavern_planner_vtable*>(d->vtable);
      hooks = got == want && v->plan && v->last_error;
      break;
    }
  }
  if (got != want) {
    *why = std::string(kind_name(d->kind)) + " vtable size " + std::to_string(got) + ", expected " +
           std::to_string(want) + older;
    return false;
  }
  if (!hooks) {
    *why = std::string(kind_name(d->kind)) + " vtable lacks a required function";
    return false;
  }
  return true;
}

}  // namespace

std::optional<PluginLibrary> open_plugin(const std::string& path, std::string* reason) {
  auto fail = [&](const std::string& why) -> std::optional<PluginLibrary> {
    if (reason) *reason = path + ": " + why;
    return std::nullopt;
  };
  dlerror();
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* e = dlerror();
    return fail(std::string("cannot load: ") + (e ? e : "unknown dlopen error"));
  }
  std::shared_ptr<void> handle(h, [](void* p) { dlclose(p); });
  dlerror();
  void* sym = dlsym(h, CAVERN_ENTRY_SYMBOL);
  if (!sym) return fail("no entry symbol '" CAVERN_ENTRY_SYMBOL "' (not a cavern plugin)");
  auto entry = reinterpret_cast<cavern_entry_fn>(sym);
  const cavern_descriptor* d = entry();
  if (!d) return fail("entry symbol returned no descriptor");
  // The first two fields are the same in every ABI version: read them before anything else.
  if (d->abi_version != CAVERN_ABI_VERSION)
    return fail("ABI version " + std::to_string(d->abi_version) + ", expected " +
                std::to_string(CAVERN_ABI_VERSION));
  if (d->descriptor_size != sizeof(cavern_descriptor))
    return fail("descriptor size " + std::to_string(d->descriptor_size) + ", expected " +
                std::to_string(sizeof(cavern_descriptor)));
  if (d->kind < CAVERN_KIND_VEHICLE || d->kind > CAVERN_KIND_PLANNER)
    return fail("unknown plugin kind " + std::to_string(d->kind));
  if (!d->name || !*d->name) return fail("descriptor has no name");
  if (!d->version || !*d->version) return fail("descriptor has no version");
  if (!d->create || !d->destroy) return fail("descriptor lacks create or destroy");
  std::string why;
  if (!check_vtable(d, &why)) return fail(why);
  PluginLibrary lib;
  lib.path = path;
  lib.handle = std::move(handle);
  lib.desc = d;
  return lib;
}

PluginInstance& PluginInstance::operator=(PluginInstance&& o) noexcept {
  if (this != &o) {
    reset();
    lib_ = std::move(o.lib_);
    self_ = o.self_;
    o.self_ = nullptr;
  }
  return *this;
}

void PluginInstance::reset() {
  if (self_ && lib_.desc) lib_.desc->destroy(self_);
  self_ = nullptr;
  lib_ = PluginLibrary{};
}

const char* PluginInstance::last_error() const {
  if (!self_) return "no instance";
  const char* e = nullptr;
  // last_error sits at the same place in no two vtables: look it up by kind.
  switch (lib_.desc->kind) {
    case CAVERN_KIND_VEHICLE:
      e = vtable<cavern_vehicle_vtable>()->last_error(self_);
      break;
    case CAVERN_KIND_BACKUP:
      e = vtable<cavern_backup_vtable>()->last_error(self_);
      break;
    case CAVERN_KIND_FILTER:
      e = vtable<cavern_filter_vtable>()->last_error(self_);
      break;
    case CAVERN_KIND_PLANNER:
      e = vtable<cavern_planner_vtable>()->last_error(self_);
      break;
  }
  return e ? e : "no reason given";
}

std::vector<std::string> PluginRegistry::default_dirs() {
  std::vector<std::string> dirs;
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path bin = exe.parent_path();
    // The same layout in the build tree and an install: bin/cavern, lib/cavern/plugins/.
    fs::path p = bin.parent_path() / "lib" / "cavern" / "plugins";
    if (fs::is_directory(p, ec)) dirs.push_back(p.lexically_normal().string());
  }
#ifdef CAVERN_INSTALL_PLUGIN_DIR
  if (fs::is_directory(CAVERN_INSTALL_PLUGIN_DIR, ec)) dirs.push_back(CAVERN_INSTALL_PLUGIN_DIR);
#endif
#ifdef CAVERN_BUILD_PLUGIN_DIR
  if (fs::is_directory(CAVERN_BUILD_PLUGIN_DIR, ec)) dirs.push_back(CAVERN_BUILD_PLUGIN_DIR);
#endif
  return dirs;
}

PluginRegistry::PluginRegistry(const std::vector<std::string>& extra_dirs) {
  std::vector<std::string> all = default_dirs();
  if (const char* env = std::getenv("CAVERN_PLUGIN_PATH")) {
    std::string s = env;
    size_t start = 0;
    while (start <= s.size()) {
      size_t end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      if (end > start) all.push_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  for (const auto& d : extra_dirs) all.push_back(d);
  for (const auto& d : all) {
    std::error_code ec;
    std::string canon = fs::weakly_canonical(d, ec).string();
    if (ec) canon = d;
    if (std::find(dirs_.begin(), dirs_.end(), canon) != dirs_.end()) continue;
    dirs_.push_back(canon);
    scan(canon);
  }
}

void PluginRegistry::scan(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".so") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());  // deterministic precedence within a folder
  for (const auto& f : files) {
    std::string why;
    auto lib = open_plugin(f, &why);
    if (!lib) {
      rejected_.push_back(why);
      continue;
    }
    bool dup = std::any_of(plugins_.begin(), plugins_.end(), [&](const PluginLibrary& p) {
      return p.kind() == lib->kind() && p.name() == lib->name();
    });
    if (!dup) plugins_.push_back(std::move(*lib));
  }
}

const PluginLibrary& PluginRegistry::find(uint32_t kind, const std::string& name,
                                          const std::string& where) const {
  for (const auto& p : plugins_)
    if (p.kind() == kind && p.name() == name) return p;
  std::string avail;
  for (const auto& p : plugins_)
    if (p.kind() == kind) avail += (avail.empty() ? "" : ", ") + p.name();
  std::string msg = std::string("no ") + kind_name(kind) + " plugin named '" + name +
                    "' (available: " + (avail.empty() ? "none" : avail) + ")";
  for (const auto& r : rejected_)
    if (r.find("/" + name + ".so:") != std::string::npos) msg += "; rejected " + r;
  throw InputError(located("", where, msg));
}

PluginInstance PluginRegistry::create(uint32_t kind, const std::string& name, const Json& params,
                                      const cavern_host* host, const std::string& file,
                                      const std::string& section_ptr) const {
  const PluginLibrary& lib =
      find(kind, name, (file.empty() ? "" : file + ": ") + section_ptr + "/plugin");
  const std::string params_ptr = section_ptr + "/params";
  char err[1024] = {0};
  std::string text = params.is_null() ? "{}" : params.dump();
  void* self = lib.desc->create(text.c_str(), host, err, sizeof err);
  if (!self) {
    std::string e = err[0] ? err : "create failed with no reason";
    // Plugin messages start with a pointer relative to the params object: make it absolute.
    if (!e.empty() && e[0] == '/')
      e = params_ptr + e;
    else
      e = params_ptr + ": " + e;
    throw InputError(located(file, "", e));
  }
  return PluginInstance(lib, self);
}

}  // namespace cavern
