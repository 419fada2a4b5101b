// Filter plugin `speed_limit`: scales the command down so its speed never exceeds a cap.
//
// Params:
//   max_speed_mps  [m/s]  number > 0, default 2: the cap on |(vx, vy, vz)|
#include <cavern/sdk.hpp>
#include <cmath>

namespace {

class SpeedLimit {
 public:
  struct Params {
    double max_speed_mps = 2.0;
  };
  static const cavern::ParamTable<Params>& param_table() {
    static const cavern::ParamTable<Params> t{cavern::number(
        "max_speed_mps", &Params::max_speed_mps, "m/s", "speed cap", cavern::positive())};
    return t;
  }
  SpeedLimit(const Params& p, const cavern_host*) : p_(p) {}

  void filter(const cavern_filter_input& in, cavern_filter_output& out) const {
    const double s =
        std::sqrt(in.v_in[0] * in.v_in[0] + in.v_in[1] * in.v_in[1] + in.v_in[2] * in.v_in[2]);
    const double k = s > p_.max_speed_mps ? p_.max_speed_mps / s : 1.0;
    for (int i = 0; i < 3; ++i) out.v_safe[i] = k * in.v_in[i];
    out.v_safe[3] = in.v_in[3];
    out.lambda = k;
  }

 private:
  Params p_;
};

}  // namespace

CAVERN_REGISTER_PLUGIN(CAVERN_KIND_FILTER, SpeedLimit, "speed_limit", "1.0.0",
                       "caps the commanded speed (an out-of-tree example)")
