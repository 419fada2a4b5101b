/* cavern plugin ABI, version 1.
 *
 * This header is plain C so that the boundary between the engine and a plugin is a set of
 * C structs and function pointers: no C++ object, exception or allocator crosses it.
 * C++ plugin authors normally include <cavern/sdk.hpp>, which builds these tables from
 * ordinary classes and catches every exception at the boundary.
 *
 * Handshake. A plugin library exports exactly one symbol, `cavern_plugin_entry`, returning
 * a pointer to a static cavern_descriptor. Before touching anything else the host checks,
 * in this order: abi_version == CAVERN_ABI_VERSION, descriptor_size == sizeof(cavern_descriptor),
 * kind is one of cavern_kind, name and version are non-empty, and the kind's vtable is
 * present with vtable_size equal to the host's sizeof of that vtable, or, for a vtable that
 * has grown by optional members appended at its end, to one of its earlier sizes (the
 * vehicle vtable: CAVERN_VEHICLE_VTABLE_SIZE_1_0 and _1_1; the backup vtable:
 * CAVERN_BACKUP_VTABLE_SIZE_1_0; the planner vtable: CAVERN_PLANNER_VTABLE_SIZE_1_0). A member
 * beyond the plugin's vtable_size is absent: read appended members only through
 * CAVERN_VTABLE_HAS (the SDK's VehicleRef and BackupRef do).
 *
 * Conventions for every function pointer below:
 *  - return 0 on success, non-zero on failure; after a failure the host calls
 *    last_error(self) for a one-line reason (valid until the next call on that instance);
 *  - numbers written to outputs must be finite; the host checks and counts violations;
 *  - NULL function pointers mean "not provided" where the comment says optional.
 *
 * State layout contract for every vehicle: x[0..2] position (m, world ENU), x[3..5] velocity
 * (m/s, world). Further entries are the vehicle's own (see its names()).
 * Velocity commands are always 4 numbers: vx, vy, vz (m/s, world) and yaw rate (rad/s).
 */
#ifndef CAVERN_PLUGIN_ABI_H
#define CAVERN_PLUGIN_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CAVERN_ABI_VERSION 1u
#define CAVERN_ENTRY_SYMBOL "cavern_plugin_entry"

#if defined(_WIN32)
#define CAVERN_PLUGIN_EXPORT __declspec(dllexport)
#else
#define CAVERN_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

typedef enum cavern_kind {
  CAVERN_KIND_VEHICLE = 1,
  CAVERN_KIND_BACKUP = 2,
  CAVERN_KIND_FILTER = 3,
  CAVERN_KIND_PLANNER = 4
} cavern_kind;

/* A closed interval [lo, hi] as it crosses the boundary. */
typedef struct cavern_interval {
  double lo;
  double hi;
} cavern_interval;

/* Kinematic view of a vehicle state, vehicle-independent (used by backups and planners). */
typedef struct cavern_kinematics {
  double position[3]; /* m, world */
  double velocity[3]; /* m/s, world */
  double rpy[3];      /* rad: roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) */
  double omega[3];    /* rad/s, body frame */
} cavern_kinematics;

typedef struct cavern_kinematics_interval {
  cavern_interval position[3];
  cavern_interval velocity[3];
  cavern_interval rpy[3];
  cavern_interval omega[3];
} cavern_kinematics_interval;

/* ---------------------------------------------------------------- vehicle */

typedef struct cavern_vehicle_info {
  uint32_t state_dim;             /* n, at most CAVERN_MAX_STATE */
  uint32_t input_dim;             /* m, at most CAVERN_MAX_INPUT */
  double collision_radius_m;      /* radius of the collision sphere centred on x[0..2] */
  double mass_kg;                 /* used to turn a force bound into an acceleration bound */
  const char* const* state_names; /* n names, static storage */
  const char* const* input_names; /* m names, static storage */
} cavern_vehicle_info;

#define CAVERN_MAX_STATE 32u
#define CAVERN_MAX_INPUT 8u

typedef struct cavern_vehicle_vtable {
  uint32_t vtable_size; /* sizeof(cavern_vehicle_vtable) */
  /* required */
  int (*info)(void* self, cavern_vehicle_info* out);
  /* x_dot = f(x, u, d); d is the external force on the centre of mass (N, world). */
  int (*dynamics)(void* self, const double* x, const double* u, const double* d, double* xdot);
  /* The same f over boxes. Called with the FPU rounding mode set upward by the host (which
   * holds one cavern::RoundingGuard per flow), so the plugin must use cavern::IntervalRaw. */
  int (*dynamics_interval)(void* self, const cavern_interval* x, const double* u,
                           const cavern_interval* d, cavern_interval* xdot);
  /* u = k(x, v_des) with v_des = vx, vy, vz, yaw rate. */
  int (*controller)(void* self, const double* x, const double* v_des, double* u);
  /* The hover equilibrium at a position and yaw (rad). */
  int (*hover_state)(void* self, const double* position, double yaw, double* x);
  int (*kinematics)(void* self, const double* x, cavern_kinematics* out);
  /* Interval kinematics of a box; called under upward rounding like dynamics_interval. */
  int (*kinematics_interval)(void* self, const cavern_interval* x, cavern_kinematics_interval* out);
  /* Clamp/normalise a state after an integration step (e.g. wrap yaw); optional. */
  int (*normalize)(void* self, double* x);
  const char* (*last_error)(void* self);
  /* ---- appended members: optional, present only when vtable_size covers them ---- */
  /* The i-th component (0 <= i < state_dim) of the same interval f as dynamics_interval, on
   * the same box and under the same upward rounding: *xdot_i must ENCLOSE {f_i(x, u, d) : x in
   * the box, d in the force box}. Meant to be identical to component i of dynamics_interval
   * (callers may rely on that for reproducibility), and cheaper when f_i depends on few
   * components (e.g. a rotor speed); a plugin may compute the whole f and return component i.
   * Optional (NULL = not provided; callers then evaluate dynamics_interval). */
  int (*dynamics_interval_component)(void* self, uint32_t i, const cavern_interval* x,
                                     const double* u, const cavern_interval* d,
                                     cavern_interval* xdot_i);
  /* For a component i whose derivative depends on x_i and u only (under a held u, a scalar
   * autonomous ODE x_i' = g(x_i), e.g. a rotor speed driven by its voltage): an enclosure of
   * x_i(t + h) for every solution with x_i(t) in x0, given that every such solution stays in
   * `range` on [t, t + h] (the caller's a priori enclosure; it contains x0). Writes
   * *handled = 1 and *out; for any other component writes *handled = 0 and leaves *out alone.
   * Called under upward rounding like dynamics_interval. Meant to be much tighter than a
   * first-order step (a scalar flow preserves order, so the plugin can bound the two end
   * points' solutions with a higher-order Taylor bound). Optional (NULL = none). */
  int (*scalar_component_step)(void* self, uint32_t i, cavern_interval x0, cavern_interval range,
                               const double* u, double h, cavern_interval* out, int* handled);
} cavern_vehicle_vtable;

/* Earlier sizes of the vehicle vtable, which the host accepts (and sizeof(cavern_vehicle_vtable)):
 * before dynamics_interval_component was appended, and before scalar_component_step was. */
#define CAVERN_VEHICLE_VTABLE_SIZE_1_0 offsetof(cavern_vehicle_vtable, dynamics_interval_component)
#define CAVERN_VEHICLE_VTABLE_SIZE_1_1 offsetof(cavern_vehicle_vtable, scalar_component_step)

/* Nonzero when the vtable pointed to by vt (of struct type TYPE) is large enough to hold
 * MEMBER and MEMBER is not NULL. */
#define CAVERN_VTABLE_HAS(vt, TYPE, MEMBER) \
  ((vt)->vtable_size >= offsetof(TYPE, MEMBER) + sizeof(((TYPE*)0)->MEMBER) && (vt)->MEMBER != NULL)

/* ---------------------------------------------------------------- backup */

struct cavern_obstacles; /* the sensed cloud, defined with the host services below */

typedef struct cavern_backup_vtable {
  uint32_t vtable_size;
  /* v_b(x): the backup velocity command (4 numbers). */
  int (*velocity)(void* self, const cavern_kinematics* k, double* v_b);
  /* h_b(x) >= 0 inside the backup set S_b. */
  int (*backup_set)(void* self, const cavern_kinematics* k, double* h_b);
  /* A lower bound of h_b over a box (under upward rounding); optional. */
  int (*backup_set_interval)(void* self, const cavern_kinematics_interval* k, double* h_b_lower);
  const char* (*last_error)(void* self);
  /* ---- appended members: optional, present only when vtable_size covers them ---- */
  /* v_b(x) for a policy that also looks at the sensed cloud (e.g. one that backs away from
   * it), with the cloud the caller sees now; obstacles may be NULL (no cloud: the policy
   * must then give what it gives far from everything). When present, hosts and filters call
   * it instead of velocity wherever they have a cloud, including at every step of a
   * predicted backup trajectory (the cloud is fixed between scans). Optional (NULL = the
   * policy ignores the cloud; velocity is called). */
  int (*velocity_near)(void* self, const cavern_kinematics* k,
                       const struct cavern_obstacles* obstacles, double* v_b);
} cavern_backup_vtable;

/* The backup vtable's size before velocity_near was appended, which the host accepts too. */
#define CAVERN_BACKUP_VTABLE_SIZE_1_0 offsetof(cavern_backup_vtable, velocity_near)

/* ---------------------------------------------------------------- host services */

/* The sensed obstacle cloud as filters and planners see it: fixed between scans. */
typedef struct cavern_obstacles {
  void* ctx;
  size_t count;         /* number of points */
  const double* points; /* 3*count, world frame */
  /* Distance from p to the nearest point; index written to *index (may be NULL).
   * Returns +inf distance when the cloud is empty. */
  double (*nearest)(void* ctx, const double* p, size_t* index);
  /* Distance from the axis-aligned box [lo, hi] to the nearest point (0 if one is inside). */
  double (*box_distance)(void* ctx, const double* lo, const double* hi);
  /* Up to max_out indices of points within radius r of p, nearest first; returns how many
   * there are in all (may exceed max_out). */
  size_t (*within)(void* ctx, const double* p, double r, size_t* out, size_t max_out);
  /* The k nearest points' indices, nearest first; returns how many were written. */
  size_t (*k_nearest)(void* ctx, const double* p, size_t k, size_t* out);
} cavern_obstacles;

/* A vehicle instance handed to another plugin (e.g. the filter's prediction model). */
typedef struct cavern_vehicle_ref {
  void* self;
  const cavern_vehicle_vtable* vt;
} cavern_vehicle_ref;

typedef struct cavern_backup_ref {
  void* self;
  const cavern_backup_vtable* vt;
} cavern_backup_ref;

/* Bounds the scenario promises (DESIGN.md, "uncertainty"); all half-widths. */
typedef struct cavern_uncertainty {
  double position_m;
  double velocity_mps;
  double attitude_rad;
  double rate_radps;
  double max_force_n; /* per axis, on the centre of mass */
} cavern_uncertainty;

/* What the host gives filters and planners when they are created. Lives as long as the run. */
typedef struct cavern_host {
  uint32_t struct_size;
  cavern_vehicle_ref vehicle; /* the plant model with the scenario's params */
  cavern_backup_ref backup;   /* the scenario's backup policy */
  cavern_uncertainty uncertainty;
  double control_dt_s;
  double physics_dt_s;
  /* Creates another instance of the scenario's vehicle plugin with params = the scenario's
   * params merged with patch_json (RFC 7386). The host owns it (freed at the end of the run).
   * Returns 0 on success; on failure writes a reason into err. */
  int (*make_vehicle)(void* host_ctx, const char* patch_json, cavern_vehicle_ref* out, char* err,
                      size_t err_len);
  void* host_ctx;
} cavern_host;

/* ---------------------------------------------------------------- filter */

typedef struct cavern_filter_input {
  double t;            /* s */
  const double* x_hat; /* state estimate, state_dim numbers */
  uint32_t state_dim;
  const double* v_in; /* 4 numbers: the command entering this filter */
  const cavern_obstacles* obstacles;
} cavern_filter_input;

/* A sample of the predicted backup trajectory, for the viewer. */
typedef struct cavern_traj_sample {
  double t;           /* s from now */
  double position[3]; /* nominal */
  double box_lo[3];   /* robust mode: position box; equals position otherwise */
  double box_hi[3];
  double h; /* barrier at this sample */
} cavern_traj_sample;

typedef struct cavern_filter_output {
  double v_safe[4];
  /* Diagnostics; the host pre-fills them with NaN = "not reported". */
  double h_T;            /* the barrier the filter evaluated (m) */
  double lambda;         /* blend factor in [0, 1]; 1 = v_in passed unchanged */
  int32_t backup_active; /* 1 if the backup command dominates, 0 if not, -1 unknown */
  /* Optional trajectory: the host provides capacity; the filter writes count <= capacity. */
  cavern_traj_sample* traj;
  uint32_t traj_capacity;
  uint32_t traj_count;
} cavern_filter_output;

typedef struct cavern_filter_vtable {
  uint32_t vtable_size;
  int (*filter)(void* self, const cavern_filter_input* in, cavern_filter_output* out);
  const char* (*last_error)(void* self);
} cavern_filter_vtable;

/* ---------------------------------------------------------------- planner */

typedef struct cavern_scan {
  size_t count;          /* returned points (misses excluded) */
  const double* points;  /* 3*count, world frame */
  const double* origins; /* 3*count, sensor origin in world at each point's time */
  const double* times;   /* count, s */
  double max_range_m;
  size_t miss_count;          /* rays with no return */
  const double* miss_dirs;    /* 3*miss_count unit directions in world (for free-space carving) */
  const double* miss_origins; /* 3*miss_count */
} cavern_scan;

typedef struct cavern_planner_input {
  double t;
  cavern_kinematics state;     /* from the estimate */
  const cavern_scan* new_scan; /* non-NULL on the tick a scan completes */
  const cavern_obstacles* obstacles;
} cavern_planner_input;

typedef struct cavern_planner_output {
  double v_des[4];
  int32_t done; /* 1 when the planner has nothing left to do */
} cavern_planner_output;

typedef struct cavern_planner_vtable {
  uint32_t vtable_size;
  int (*plan)(void* self, const cavern_planner_input* in, cavern_planner_output* out);
  /* Optional: 1 if each point's map cell is known (free or occupied), for coverage. */
  int (*known)(void* self, const double* points, size_t count, uint8_t* out);
  /* Optional: save the map (e.g. OctoMap .bt) to path. */
  int (*save_map)(void* self, const char* path);
  /* Optional: a JSON object of diagnostics (path, carrot, frontiers), valid until next call. */
  const char* (*diagnostics)(void* self);
  const char* (*last_error)(void* self);
  /* Appended (optional): each point's map cell as CAVERN_CELL_UNKNOWN, CAVERN_CELL_FREE or
   * CAVERN_CELL_OCCUPIED, for sensors.obstacles.unknown.occupied (the map's walls near the
   * vehicle as obstacles to the filters). */
  int (*cell_state)(void* self, const double* points, size_t count, uint8_t* out);
} cavern_planner_vtable;

enum { CAVERN_CELL_UNKNOWN = 0, CAVERN_CELL_FREE = 1, CAVERN_CELL_OCCUPIED = 2 };

/* The planner vtable's size before cell_state was appended, which the host accepts too. */
#define CAVERN_PLANNER_VTABLE_SIZE_1_0 offsetof(cavern_planner_vtable, cell_state)

/* ---------------------------------------------------------------- descriptor */

typedef struct cavern_descriptor {
  uint32_t abi_version;     /* CAVERN_ABI_VERSION */
  uint32_t descriptor_size; /* sizeof(cavern_descriptor) */
  uint32_t kind;            /* cavern_kind */
  const char* name;         /* as used in scenarios, e.g. "quadrotor16" */
  const char* version;      /* the plugin's own version, e.g. "1.0.0" */
  const char* summary;      /* one line */
  /* JSON array documenting params: [{"key","type","unit","default","required","doc"}]. */
  const char* params_doc;
  /* Creates an instance from a JSON object of params. On failure returns NULL and writes a
   * one-line reason naming the key as a JSON pointer (e.g. "/mass_kg: expected ..."). host may
   * be NULL for vehicles and backups. */
  void* (*create)(const char* params_json, const cavern_host* host, char* err, size_t err_len);
  void (*destroy)(void* self);
  /* Points to the kind's vtable (cavern_vehicle_vtable, ...). */
  const void* vtable;
} cavern_descriptor;

typedef const cavern_descriptor* (*cavern_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* CAVERN_PLUGIN_ABI_H */
