// Vehicle plugin `point_mass`: a thin adapter from PointMassModel (point_mass_model.hpp,
// which documents the model and its params) to the cavern ABI.
#include <cavern/sdk.hpp>

#include "point_mass_model.hpp"

namespace cavern::plugins {
namespace {

class PointMassPlugin {
 public:
  using Params = PointMassModel::Params;
  static const ParamTable<Params>& param_table() { return PointMassModel::param_table(); }
  PointMassPlugin(const Params& p, const cavern_host*) : model_(p) {}

  cavern_vehicle_info info() const { return model_.info(); }
  void dynamics(const double* x, const double* u, const double* d, double* xdot) const {
    model_.dynamics(x, u, d, xdot);
  }
  void dynamics_interval(const IntervalRaw* x, const double* u, const IntervalRaw* d,
                         IntervalRaw* xdot) const {
    model_.dynamics_interval(x, u, d, xdot);
  }
  void controller(const double* x, const double* v_des, double* u) const {
    model_.controller(x, v_des, u);
  }
  void hover_state(const double* position, double yaw, double* x) const {
    model_.hover_state(position, yaw, x);
  }
  cavern_kinematics kinematics(const double* x) const { return model_.kinematics(x); }
  cavern_kinematics_interval kinematics_interval(const IntervalRaw* x) const {
    return model_.kinematics_interval(x);
  }

 private:
  PointMassModel model_;
};

}  // namespace
}  // namespace cavern::plugins

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_VEHICLE, cavern::plugins::PointMassPlugin, "point_mass", "1.0.0",
                       "point mass with a first-order velocity response (fast tests)")
