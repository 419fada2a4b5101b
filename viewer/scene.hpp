// Building overlay geometry (ribbons, boxes, markers, the vehicle) and colour maps.
#ifndef CAVERN_VIEWER_SCENE_HPP
#define CAVERN_VIEWER_SCENE_HPP

#include <Eigen/Core>
#include <vector>

#include "viewer/render.hpp"

namespace cavern::viewer {

using V3 = Eigen::Vector3d;

// Colour maps on [0, 1].
Rgba colormap_speed(double u);   // dark blue -> cyan -> yellow -> red (turbo-like)
Rgba colormap_backup(double u);  // yellow (start of the backup trajectory) -> blue (end)
Rgba with_alpha(Rgba c, uint8_t a);

// A polyline as a camera-facing ribbon of width_m (one colour per point).
void add_ribbon(Overlays& ov, const std::vector<V3>& pts, const std::vector<Rgba>& cols,
                double width_m, const Camera& cam);
// Box edges as 1 px lines.
void add_wire_box(Overlays& ov, const V3& lo, const V3& hi, Rgba c);
// A shaded (CPU-lit) solid box given by its centre, half extents and rotation.
void add_solid_box(Overlays& ov, const V3& centre, const V3& half, const Eigen::Matrix3d& R,
                   Rgba c);
// A low-poly shaded sphere.
void add_sphere(Overlays& ov, const V3& centre, double radius, Rgba c, int rings = 6);
// A flat ring (marker) in the plane perpendicular to normal.
void add_ring(Overlays& ov, const V3& centre, const V3& normal, double r_in, double r_out, Rgba c,
              int segments = 32);
// A quadrotor: body, four arms, four rotor discs; rpy in radians (R = Rz Ry Rx).
void add_quadrotor(Overlays& ov, const V3& pos, double roll, double pitch, double yaw, double arm_m,
                   Rgba body);
// Grid lines on the plane z = z0 covering [x0, x1] x [y0, y1].
void add_grid(Overlays& ov, double x0, double x1, double y0, double y1, double z0, double spacing,
              Rgba c);

Eigen::Matrix3d rpy_matrix(double roll, double pitch, double yaw);

}  // namespace cavern::viewer

#endif
