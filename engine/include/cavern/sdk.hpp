// The C++ side of the cavern plugin SDK.
//
// Write a plugin as an ordinary class; one registration macro turns it into the C ABI of
// plugin_abi.h, catching every exception at the boundary and turning it into an error
// string. A plugin class has
//
//   using Params = MyParams;                            // plain struct with defaults
//   static const cavern::ParamTable<Params>& param_table();
//   MyPlugin(const Params& p, const cavern_host* host); // may throw; host is NULL for
//                                                      // vehicles and backups, which may
//                                                      // instead have MyPlugin(const Params&)
//
// and, by kind:
//   vehicle: cavern_vehicle_info info() const;
//            void dynamics(const double* x, const double* u, const double* d, double* xdot) const;
//            void dynamics_interval(const cavern::IntervalRaw* x, const double* u,
//                                   const cavern::IntervalRaw* d, cavern::IntervalRaw* xdot) const;
//            void controller(const double* x, const double* v_des, double* u) const;
//            void hover_state(const double* position, double yaw, double* x) const;
//            cavern_kinematics kinematics(const double* x) const;
//            cavern_kinematics_interval kinematics_interval(const cavern::IntervalRaw* x) const;
//            optional: void normalize(double* x) const;
//                      cavern::IntervalRaw dynamics_interval_component(size_t i,
//                          const cavern::IntervalRaw* x, const double* u,
//                          const cavern::IntervalRaw* d) const;
//                      (component i of dynamics_interval, computed alone; must enclose it
//                      and should equal it bit for bit. Without it the vtable slot is NULL.)
//                      bool scalar_component_step(size_t i, const cavern::IntervalRaw& x0,
//                          const cavern::IntervalRaw& range, const double* u, double h,
//                          cavern::IntervalRaw& out) const;
//                      (plugin_abi.h: x_i after a step h of a component whose derivative
//                      depends on x_i and u only; false for other components.)
//   backup:  void velocity(const cavern_kinematics& k, double* v_b) const;
//            and/or void velocity(const cavern_kinematics& k, const cavern_obstacles* obstacles,
//                                 double* v_b) const;
//            (the second form, a policy that looks at the sensed cloud, fills velocity_near;
//            obstacles may be null. With it alone, velocity() is called with a null cloud.)
//            double backup_set(const cavern_kinematics& k) const;
//            double backup_set_lower(const cavern_kinematics_interval& k) const;
//   filter:  void filter(const cavern_filter_input& in, cavern_filter_output& out);
//   planner: void plan(const cavern_planner_input& in, cavern_planner_output& out);
//            optional: void known(const double* pts, size_t n, uint8_t* out);
//                      void cell_state(const double* pts, size_t n, uint8_t* out);
//                      (CAVERN_CELL_UNKNOWN, _FREE or _OCCUPIED per point)
//                      void save_map(const std::string& path);
//                      std::string diagnostics();
//
// then, in exactly one source file of the library:
//   CAVERN_REGISTER_PLUGIN(CAVERN_KIND_VEHICLE, MyPlugin, "my_vehicle", "1.0.0", "one line");
#ifndef CAVERN_SDK_HPP
#define CAVERN_SDK_HPP

#include <cmath>
#include <concepts>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "cavern/interval.hpp"
#include "cavern/params.hpp"
#include "cavern/plugin_abi.h"

namespace cavern {

// Thrown by the SDK's reference wrappers when a call into another plugin fails.
class PluginCallError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Convenience wrapper over a vehicle handed to a plugin (e.g. the filter's prediction model).
class VehicleRef {
 public:
  VehicleRef() = default;
  explicit VehicleRef(cavern_vehicle_ref r) : r_(r) {
    if (!r_.vt || !r_.self) throw PluginCallError("vehicle reference is empty");
    check(r_.vt->info(r_.self, &info_), "info");
    // An appended member: absent if the plugin's vtable predates it.
    if (CAVERN_VTABLE_HAS(r_.vt, cavern_vehicle_vtable, dynamics_interval_component))
      component_ = r_.vt->dynamics_interval_component;
    if (CAVERN_VTABLE_HAS(r_.vt, cavern_vehicle_vtable, scalar_component_step))
      scalar_ = r_.vt->scalar_component_step;
  }
  const cavern_vehicle_info& info() const { return info_; }
  size_t n() const { return info_.state_dim; }
  size_t m() const { return info_.input_dim; }
  void dynamics(const double* x, const double* u, const double* d, double* xdot) const {
    check(r_.vt->dynamics(r_.self, x, u, d, xdot), "dynamics");
  }
  void dynamics_interval(const cavern_interval* x, const double* u, const cavern_interval* d,
                         cavern_interval* xdot) const {
    check(r_.vt->dynamics_interval(r_.self, x, u, d, xdot), "dynamics_interval");
  }
  // True when the vehicle provides dynamics_interval_component itself.
  bool has_dynamics_interval_component() const { return component_ != nullptr; }
  // Component i of dynamics_interval over the box: the vehicle's own hook when it has one,
  // otherwise the whole interval f, of which component i is returned. Same rounding contract.
  void dynamics_interval_component(size_t i, const cavern_interval* x, const double* u,
                                   const cavern_interval* d, cavern_interval* xdot_i) const {
    if (i >= n())
      throw PluginCallError("vehicle dynamics_interval_component: no component " +
                            std::to_string(i) + " in " + std::to_string(n()));
    if (component_) {
      check(component_(r_.self, static_cast<uint32_t>(i), x, u, d, xdot_i),
            "dynamics_interval_component");
      return;
    }
    cavern_interval all[CAVERN_MAX_STATE];
    dynamics_interval(x, u, d, all);
    *xdot_i = all[i];
  }
  // True when the vehicle provides scalar_component_step.
  bool has_scalar_component_step() const { return scalar_ != nullptr; }
  // The vehicle's scalar_component_step; false (out untouched) if component i is not scalar or
  // the vehicle has no such hook.
  bool scalar_component_step(size_t i, cavern_interval x0, cavern_interval range, const double* u,
                             double h, cavern_interval* out) const {
    if (!scalar_ || i >= n()) return false;
    int handled = 0;
    check(scalar_(r_.self, static_cast<uint32_t>(i), x0, range, u, h, out, &handled),
          "scalar_component_step");
    return handled != 0;
  }
  void controller(const double* x, const double* v_des, double* u) const {
    check(r_.vt->controller(r_.self, x, v_des, u), "controller");
  }
  void hover_state(const double* p, double yaw, double* x) const {
    check(r_.vt->hover_state(r_.self, p, yaw, x), "hover_state");
  }
  cavern_kinematics kinematics(const double* x) const {
    cavern_kinematics k{};
    check(r_.vt->kinematics(r_.self, x, &k), "kinematics");
    return k;
  }
  cavern_kinematics_interval kinematics_interval(const cavern_interval* x) const {
    cavern_kinematics_interval k{};
    check(r_.vt->kinematics_interval(r_.self, x, &k), "kinematics_interval");
    return k;
  }
  void normalize(double* x) const {
    if (r_.vt->normalize) check(r_.vt->normalize(r_.self, x), "normalize");
  }
  const cavern_vehicle_ref& raw() const { return r_; }

 private:
  void check(int rc, const char* what) const {
    if (rc != 0) {
      const char* e = r_.vt->last_error ? r_.vt->last_error(r_.self) : nullptr;
      throw PluginCallError(std::string("vehicle ") + what + " failed: " + (e ? e : "no reason"));
    }
  }
  cavern_vehicle_ref r_{};
  cavern_vehicle_info info_{};
  decltype(cavern_vehicle_vtable::dynamics_interval_component) component_ = nullptr;
  decltype(cavern_vehicle_vtable::scalar_component_step) scalar_ = nullptr;
};

class BackupRef {
 public:
  BackupRef() = default;
  explicit BackupRef(cavern_backup_ref r) : r_(r) {
    if (!r_.vt || !r_.self) throw PluginCallError("backup reference is empty");
    if (CAVERN_VTABLE_HAS(r_.vt, cavern_backup_vtable, velocity_near)) near_ = r_.vt->velocity_near;
  }
  // v_b at k. A policy that looks at the cloud (velocity_near) gets `obstacles` (may be null);
  // one that does not (or an ABI 1.0 library) gets velocity().
  void velocity(const cavern_kinematics& k, double* v_b,
                const cavern_obstacles* obstacles = nullptr) const {
    if (near_)
      check(near_(r_.self, &k, obstacles, v_b), "velocity");
    else
      check(r_.vt->velocity(r_.self, &k, v_b), "velocity");
  }
  // True when the policy looks at the cloud.
  bool uses_obstacles() const { return near_ != nullptr; }
  double backup_set(const cavern_kinematics& k) const {
    double h = 0;
    check(r_.vt->backup_set(r_.self, &k, &h), "backup_set");
    return h;
  }
  // Lower bound of h_b over a box; falls back to -inf (never in S_b) when not provided.
  double backup_set_lower(const cavern_kinematics_interval& k) const {
    if (!r_.vt->backup_set_interval) return -INFINITY;
    double h = 0;
    check(r_.vt->backup_set_interval(r_.self, &k, &h), "backup_set_interval");
    return h;
  }

 private:
  void check(int rc, const char* what) const {
    if (rc != 0) {
      const char* e = r_.vt->last_error ? r_.vt->last_error(r_.self) : nullptr;
      throw PluginCallError(std::string("backup ") + what + " failed: " + (e ? e : "no reason"));
    }
  }
  cavern_backup_ref r_{};
  decltype(cavern_backup_vtable::velocity_near) near_ = nullptr;
};

namespace sdk {

inline void write_error(char* err, size_t len, const std::string& msg) {
  if (!err || len == 0) return;
  size_t n = std::min(len - 1, msg.size());
  std::memcpy(err, msg.data(), n);
  err[n] = '\0';
}

template <class C>
struct Instance {
  std::unique_ptr<C> obj;
  std::string error;
};

// Runs f and turns any exception into a non-zero return with the instance's error set.
template <class C, class F>
int guarded(void* self, F&& f) {
  auto* inst = static_cast<Instance<C>*>(self);
  try {
    f(*inst->obj);
    return 0;
  } catch (const std::exception& e) {
    inst->error = e.what();
  } catch (...) {
    inst->error = "unknown exception";
  }
  return 1;
}

template <class C>
const char* last_error(void* self) {
  return static_cast<Instance<C>*>(self)->error.c_str();
}

template <class C>
void* create(const char* params_json, const cavern_host* host, char* err, size_t err_len) {
  try {
    auto params = C::param_table().parse_text(params_json ? params_json : "");
    auto inst = std::make_unique<Instance<C>>();
    // Classes that need no host services (vehicles, backups) may take the params alone.
    if constexpr (std::is_constructible_v<C, const typename C::Params&, const cavern_host*>)
      inst->obj = std::make_unique<C>(params, host);
    else
      inst->obj = std::make_unique<C>(params);
    return inst.release();
  } catch (const std::exception& e) {
    write_error(err, err_len, e.what());
  } catch (...) {
    write_error(err, err_len, "unknown exception in create");
  }
  return nullptr;
}

template <class C>
void destroy(void* self) {
  delete static_cast<Instance<C>*>(self);
}

// CAVERN_MAX_STATE intervals of which only the first ones used are constructed: the
// default constructor of IntervalRaw writes [0, 0], and zeroing 32 of them on every call
// cost more than a component hook itself.
struct IntervalBuffer {
  union {
    IntervalRaw v[CAVERN_MAX_STATE];
  };
  IntervalBuffer() {}
  void put(size_t i, const IntervalRaw& x) { new (&v[i]) IntervalRaw(x); }
};

template <int Kind, class C>
struct Vtable;

template <class C>
struct Vtable<CAVERN_KIND_VEHICLE, C> {
  using ComponentFn = decltype(cavern_vehicle_vtable::dynamics_interval_component);
  // The optional component hook: NULL unless C has dynamics_interval_component.
  static ComponentFn component() {
    if constexpr (requires(const C& c, size_t i, const IntervalRaw* x, const double* u) {
                    { c.dynamics_interval_component(i, x, u, x) } -> std::same_as<IntervalRaw>;
                  }) {
      return [](void* s, uint32_t i, const cavern_interval* x, const double* u,
                const cavern_interval* d, cavern_interval* xdot_i) {
        return guarded<C>(s, [&](C& c) {
          const size_t n = c.info().state_dim;
          if (i >= n)
            throw std::out_of_range("dynamics_interval_component: no component " +
                                    std::to_string(i) + " in " + std::to_string(n));
          IntervalBuffer xi, di;
          for (size_t j = 0; j < n; ++j) xi.put(j, from_abi(x[j]));
          for (size_t j = 0; j < 3; ++j) di.put(j, from_abi(d[j]));
          *xdot_i = to_abi(c.dynamics_interval_component(i, xi.v, u, di.v));
        });
      };
    } else {
      return nullptr;
    }
  }
  using ScalarFn = decltype(cavern_vehicle_vtable::scalar_component_step);
  // The optional scalar step hook: NULL unless C has scalar_component_step.
  static ScalarFn scalar() {
    if constexpr (requires(const C& c, size_t i, const IntervalRaw& x, const double* u,
                           IntervalRaw& out) {
                    { c.scalar_component_step(i, x, x, u, 0.0, out) } -> std::same_as<bool>;
                  }) {
      return [](void* s, uint32_t i, cavern_interval x0, cavern_interval range, const double* u,
                double h, cavern_interval* out, int* handled) {
        return guarded<C>(s, [&](C& c) {
          IntervalRaw r;
          *handled = c.scalar_component_step(i, from_abi(x0), from_abi(range), u, h, r) ? 1 : 0;
          if (*handled) *out = to_abi(r);
        });
      };
    } else {
      return nullptr;
    }
  }
  static const cavern_vehicle_vtable* get() {
    static const cavern_vehicle_vtable vt = {
        sizeof(cavern_vehicle_vtable),
        [](void* s, cavern_vehicle_info* out) {
          return guarded<C>(s, [&](C& c) { *out = c.info(); });
        },
        [](void* s, const double* x, const double* u, const double* d, double* xdot) {
          return guarded<C>(s, [&](C& c) { c.dynamics(x, u, d, xdot); });
        },
        [](void* s, const cavern_interval* x, const double* u, const cavern_interval* d,
           cavern_interval* xdot) {
          return guarded<C>(s, [&](C& c) {
            const size_t n = c.info().state_dim;
            IntervalBuffer xi, di, fi;
            for (size_t i = 0; i < n; ++i) xi.put(i, from_abi(x[i]));
            for (size_t i = 0; i < 3; ++i) di.put(i, from_abi(d[i]));
            for (size_t i = 0; i < n; ++i) fi.put(i, IntervalRaw());
            c.dynamics_interval(xi.v, u, di.v, fi.v);
            for (size_t i = 0; i < n; ++i) xdot[i] = to_abi(fi.v[i]);
          });
        },
        [](void* s, const double* x, const double* v, double* u) {
          return guarded<C>(s, [&](C& c) { c.controller(x, v, u); });
        },
        [](void* s, const double* p, double yaw, double* x) {
          return guarded<C>(s, [&](C& c) { c.hover_state(p, yaw, x); });
        },
        [](void* s, const double* x, cavern_kinematics* out) {
          return guarded<C>(s, [&](C& c) { *out = c.kinematics(x); });
        },
        [](void* s, const cavern_interval* x, cavern_kinematics_interval* out) {
          return guarded<C>(s, [&](C& c) {
            const size_t n = c.info().state_dim;
            IntervalRaw xi[CAVERN_MAX_STATE];
            for (size_t i = 0; i < n; ++i) xi[i] = from_abi(x[i]);
            *out = c.kinematics_interval(xi);
          });
        },
        [](void* s, double* x) {
          return guarded<C>(s, [&](C& c) {
            if constexpr (requires { c.normalize(x); }) c.normalize(x);
          });
        },
        &last_error<C>,
        component(),
        scalar()};
    return &vt;
  }
};

template <class C>
struct Vtable<CAVERN_KIND_BACKUP, C> {
  using NearFn = decltype(cavern_backup_vtable::velocity_near);
  // velocity_near, for a class with velocity(k, obstacles, v_b) (a policy that looks at the
  // cloud); null otherwise.
  static NearFn near() {
    if constexpr (requires(const C& c, const cavern_kinematics& k, const cavern_obstacles* o,
                           double* v) { c.velocity(k, o, v); })
      return [](void* s, const cavern_kinematics* k, const cavern_obstacles* o, double* v) {
        return guarded<C>(s, [&](C& c) { c.velocity(*k, o, v); });
      };
    return nullptr;
  }
  static const cavern_backup_vtable* get() {
    static const cavern_backup_vtable vt = {
        sizeof(cavern_backup_vtable),
        [](void* s, const cavern_kinematics* k, double* v) {
          return guarded<C>(s, [&](C& c) {
            if constexpr (requires { c.velocity(*k, v); })
              c.velocity(*k, v);
            else
              c.velocity(*k, static_cast<const cavern_obstacles*>(nullptr), v);
          });
        },
        [](void* s, const cavern_kinematics* k, double* h) {
          return guarded<C>(s, [&](C& c) { *h = c.backup_set(*k); });
        },
        [](void* s, const cavern_kinematics_interval* k, double* h) {
          return guarded<C>(s, [&](C& c) { *h = c.backup_set_lower(*k); });
        },
        &last_error<C>,
        near()};
    return &vt;
  }
};

template <class C>
struct Vtable<CAVERN_KIND_FILTER, C> {
  static const cavern_filter_vtable* get() {
    static const cavern_filter_vtable vt = {
        sizeof(cavern_filter_vtable),
        [](void* s, const cavern_filter_input* in, cavern_filter_output* out) {
          return guarded<C>(s, [&](C& c) { c.filter(*in, *out); });
        },
        &last_error<C>};
    return &vt;
  }
};

template <class C>
struct Vtable<CAVERN_KIND_PLANNER, C> {
  static const cavern_planner_vtable* get() {
    using KnownFn = int (*)(void*, const double*, size_t, uint8_t*);
    using SaveFn = int (*)(void*, const char*);
    using DiagFn = const char* (*)(void*);
    KnownFn known = nullptr, cell_state = nullptr;
    SaveFn save = nullptr;
    DiagFn diag = nullptr;
    if constexpr (requires(C & c, const double* p, size_t n, uint8_t* o) { c.known(p, n, o); })
      known = [](void* s, const double* p, size_t n, uint8_t* o) {
        return guarded<C>(s, [&](C& c) { c.known(p, n, o); });
      };
    if constexpr (requires(C & c, const double* p, size_t n, uint8_t* o) { c.cell_state(p, n, o); })
      cell_state = [](void* s, const double* p, size_t n, uint8_t* o) {
        return guarded<C>(s, [&](C& c) { c.cell_state(p, n, o); });
      };
    if constexpr (requires(C & c, const std::string& p) { c.save_map(p); })
      save = [](void* s, const char* path) {
        return guarded<C>(s, [&](C& c) { c.save_map(std::string(path)); });
      };
    if constexpr (requires(C & c) { c.diagnostics(); })
      diag = [](void* s) -> const char* {
        auto* inst = static_cast<Instance<C>*>(s);
        try {
          thread_local std::string buf;
          buf = inst->obj->diagnostics();
          return buf.c_str();
        } catch (...) {
          return nullptr;
        }
      };
    static const cavern_planner_vtable vt = {
        sizeof(cavern_planner_vtable),
        [](void* s, const cavern_planner_input* in, cavern_planner_output* out) {
          return guarded<C>(s, [&](C& c) { c.plan(*in, *out); });
        },
        known,
        save,
        diag,
        &last_error<C>,
        cell_state};
    return &vt;
  }
};

template <int Kind, class C>
const cavern_descriptor* describe(const char* name, const char* version, const char* summary) {
  static const std::string doc = C::param_table().doc_json();
  static const cavern_descriptor d = {CAVERN_ABI_VERSION,
                                      sizeof(cavern_descriptor),
                                      static_cast<uint32_t>(Kind),
                                      name,
                                      version,
                                      summary,
                                      doc.c_str(),
                                      &create<C>,
                                      &destroy<C>,
                                      Vtable<Kind, C>::get()};
  return &d;
}

}  // namespace sdk
}  // namespace cavern

// Exports the plugin's entry symbol. Use once per plugin library.
#define CAVERN_REGISTER_PLUGIN(KIND, CLASS, NAME, VERSION, SUMMARY)                    \
  extern "C" CAVERN_PLUGIN_EXPORT const cavern_descriptor* cavern_plugin_entry(void) { \
    return ::cavern::sdk::describe<KIND, CLASS>(NAME, VERSION, SUMMARY);               \
  }

#endif  // CAVERN_SDK_HPP
