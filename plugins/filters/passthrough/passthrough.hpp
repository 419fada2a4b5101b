// Filter plugin `passthrough`: v_safe = v_in. The unfiltered baseline.
//
// Params: none.
// Diagnostics: lambda = 1 (never intervenes), h_T not reported, backup_active = 0.
#ifndef CAVERN_PLUGINS_PASSTHROUGH_HPP
#define CAVERN_PLUGINS_PASSTHROUGH_HPP

#include <cavern/sdk.hpp>

namespace cavern::plugins {

class Passthrough {
 public:
  struct Params {};
  static const ParamTable<Params>& param_table() {
    static const ParamTable<Params> t{};
    return t;
  }
  Passthrough(const Params&, const cavern_host*) {}

  void filter(const cavern_filter_input& in, cavern_filter_output& out) const {
    for (int i = 0; i < 4; ++i) out.v_safe[i] = in.v_in[i];
    out.lambda = 1.0;
    out.backup_active = 0;
  }
};

}  // namespace cavern::plugins

#endif
