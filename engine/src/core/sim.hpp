// One run of one scenario: the loop of DESIGN.md §Data flow and the run folder it writes.
#ifndef CAVERN_CORE_SIM_HPP
#define CAVERN_CORE_SIM_HPP

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "core/json_io.hpp"
#include "core/plugins.hpp"
#include "core/scenario.hpp"

namespace cavern {

struct RunOptions {
  std::string out_dir;   // empty: runs/<name>-<seed>
  int threads = 0;       // worker threads for sensing; 0 = all cores
  bool progress = true;  // progress line on a terminal
  // When set (e.g. by a SIGINT handler), the run ends after the current control tick and
  // writes its outputs as usual; summary.json then says "interrupted": true.
  const std::atomic<bool>* stop = nullptr;
};

struct RunResult {
  Json summary;
  std::string out_dir;
};

// The host services handed to filters and planners (make_vehicle keeps its models here).
struct HostContext {
  const Scenario* sc = nullptr;
  const PluginRegistry* reg = nullptr;
  std::vector<PluginInstance> extra_vehicles;  // prediction models made by make_vehicle
  cavern_host host{};
};

// Every plugin instance of a run. Members are destroyed in reverse order: filters and the
// planner (which may hold refs to the vehicle) before the vehicle.
struct PluginSet {
  HostContext hc;
  PluginInstance plant;
  cavern_vehicle_info info{};
  PluginInstance backup;
  PluginInstance planner;
  std::vector<PluginInstance> filters;
};

// Creates and validates every plugin a scenario names (used by run and validate).
std::unique_ptr<PluginSet> make_plugin_set(const Scenario& sc, const PluginRegistry& reg);

// Runs the scenario and writes the run folder atomically (built as <out>.partial-<pid>, then
// renamed). Throws InputError (bad scenario, plugin params, mesh) or RuntimeError.
RunResult run_scenario(const Scenario& sc, const RunOptions& opt, const PluginRegistry& reg);

// summary.json keys whose values depend on the machine's speed (excluded from determinism).
const std::vector<std::string>& timing_summary_keys();

}  // namespace cavern

#endif  // CAVERN_CORE_SIM_HPP
