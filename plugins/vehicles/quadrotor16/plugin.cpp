// Vehicle plugin `quadrotor16`: a thin adapter from Quadrotor16Model to the cavern ABI.
// The model, its parameters and every sign decision are documented in quadrotor16_model.hpp.
#include <cavern/sdk.hpp>

#include "quadrotor16_model.hpp"

namespace cavern::plugins {
namespace {

class Quadrotor16Plugin {
 public:
  using Params = Quadrotor16Model::Params;
  static const ParamTable<Params>& param_table() { return Quadrotor16Model::param_table(); }
  Quadrotor16Plugin(const Params& p, const cavern_host*) : model_(p) {}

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
  void normalize(double* x) const { model_.normalize(x); }

 private:
  Quadrotor16Model model_;
};

}  // namespace
}  // namespace cavern::plugins

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_VEHICLE, cavern::plugins::Quadrotor16Plugin, "quadrotor16",
                       "1.0.0",
                       "16-state quadrotor with DC-motor voltage inputs and cascade PD velocity "
                       "control (Singletary et al. 2020, Eq. 13-21)")
