#include "app/commands.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "campaign/campaign.hpp"
#include "cavegen/cavegen.hpp"
#include "core/cave_cache.hpp"
#include "core/errors.hpp"
#include "core/plugins.hpp"
#include "core/scenario.hpp"
#include "core/sensing.hpp"
#include "core/sim.hpp"
#include "world/bench_lidar.hpp"

namespace cavern {
namespace {

// SIGINT/SIGTERM during `cavern run`: the run stops after the current tick and keeps its
// outputs. The handler is reset on delivery, so a second signal ends the process at once.
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
extern "C" void request_stop(int) { g_stop_requested.store(true, std::memory_order_relaxed); }

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = request_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// Options shared by run and validate.
struct ScenarioArgs {
  std::string file;
  std::vector<std::string> sets;
  int seed = -1;
  std::string patch, variant;
  void add(CLI::App* sub) {
    sub->add_option("scenario", file, "scenario JSON file")->required();
    sub->add_option("--set", sets,
                    "override one value: /json/pointer=VALUE (VALUE is JSON if it "
                    "parses, else a string); repeatable");
    sub->add_option("--seed", seed, "override the scenario's seed")->check(CLI::NonNegativeNumber);
    sub->add_option("--patch", patch, "apply a JSON merge patch file (RFC 7386) first")
        ->check(CLI::ExistingFile);
    sub->add_option("--variant", variant, "variant name recorded in the outputs");
  }
  Scenario load() const {
    ScenarioOverrides o;
    o.sets = sets;
    if (seed >= 0) o.seed = seed;
    o.patch_file = patch;
    o.variant = variant;
    return load_scenario(file, o);
  }
};

class RunCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand("run", "run one scenario and write its run folder");
    args_.add(sub_);
    sub_->add_option("--out", out_, "run folder (default runs/<name>-<seed>)");
    sub_->add_option("--threads", threads_, "sensing threads (0 = all cores)")
        ->check(CLI::NonNegativeNumber);
    sub_->add_flag("--quiet", quiet_, "no progress line, no result line");
  }
  int run() override {
    Scenario sc = args_.load();
    PluginRegistry reg(sc.plugin_path);
    RunOptions opt;
    opt.out_dir = out_;
    opt.threads = threads_;
    opt.progress = !quiet_;
    opt.stop = &g_stop_requested;
    install_stop_handlers();
    RunResult r = run_scenario(sc, opt, reg);
    const bool interrupted = r.summary.value("interrupted", false);
    if (interrupted)
      std::fprintf(stderr, "%s: interrupted at t = %.1f s; outputs written\n", sc.name.c_str(),
                   r.summary["sim_time_s"].get<double>());
    if (!quiet_) {
      const Json& s = r.summary;
      auto show = [&](const char* k) { return s[k].is_null() ? std::string("null") : s[k].dump(); };
      std::printf(
          "%s: sim %.1f s in %.2f s (rtf %.1f), collided=%s, min_clearance_m=%s, "
          "mean_speed_mps=%.3f, max_speed_mps=%.3f\n",
          sc.name.c_str(), s["sim_time_s"].get<double>(), s["wall_time_s"].get<double>(),
          s["rtf"].get<double>(), show("collided").c_str(), show("min_clearance_m").c_str(),
          s["mean_speed_mps"].get<double>(), s["max_speed_mps"].get<double>());
      std::printf("results: %s/summary.json\n", r.out_dir.c_str());
    }
    return interrupted ? 130 : 0;
  }

 private:
  ScenarioArgs args_;
  std::string out_;
  int threads_ = 0;
  bool quiet_ = false;
};

class ValidateCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand("validate",
                              "check a scenario and every plugin's params without running it");
    args_.add(sub_);
    sub_->add_flag("--print", print_, "print the resolved scenario");
  }
  int run() override {
    Scenario sc = args_.load();
    PluginRegistry reg(sc.plugin_path);
    auto ps = make_plugin_set(sc, reg);
    check_sensing_config(sc);
    if (print_) std::cout << sc.resolved().dump(2) << "\n";
    std::printf("%s: ok\n", args_.file.c_str());
    return 0;
  }

 private:
  ScenarioArgs args_;
  bool print_ = false;
};

class PluginsCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand("plugins", "list the plugins found: kind, version, params");
    sub_->add_option("--path", extra_, "extra plugin folders to search");
    CLI::Option* json = sub_->add_flag("--json", json_, "machine-readable output");
    sub_->add_flag("--markdown", markdown_,
                   "parameter reference as markdown, without file paths (the README's)")
        ->excludes(json);
  }
  int run() override {
    PluginRegistry reg(extra_);
    if (json_) {
      Json out = Json::array();
      for (const auto& p : reg.plugins()) {
        Json params = Json::parse(p.desc->params_doc ? p.desc->params_doc : "[]", nullptr, false);
        out.push_back({{"kind", kind_name(p.kind())},
                       {"name", p.name()},
                       {"version", p.desc->version},
                       {"summary", p.desc->summary ? p.desc->summary : ""},
                       {"file", p.path},
                       {"params", params.is_discarded() ? Json::array() : params}});
      }
      std::cout << Json{{"plugins", out}, {"rejected", reg.rejected()}, {"search_path", reg.dirs()}}
                       .dump(2)
                << "\n";
      return 0;
    }
    if (markdown_) {
      print_markdown(reg);
      return 0;
    }
    std::printf("search path:");
    for (const auto& d : reg.dirs()) std::printf(" %s", d.c_str());
    std::printf("\n");
    for_each_plugin(reg, [](const auto& p, const Json* params) {
      std::printf("\n%-8s %s %s  %s\n         %s\n", kind_name(p.kind()), p.name().c_str(),
                  p.desc->version, p.desc->summary ? p.desc->summary : "", p.path.c_str());
      if (!params) {
        std::printf("         (params documentation is not valid JSON)\n");
        return;
      }
      for (const auto& e : *params) {
        const ParamDoc d = param_doc(e);
        std::printf("    %-22s %-10s %s; %s. %s\n", d.key.c_str(),
                    d.unit.empty() ? "" : ("[" + d.unit + "]").c_str(), d.type.c_str(),
                    d.required ? "required" : ("default " + d.def).c_str(), d.doc.c_str());
      }
    });
    for (const auto& r : reg.rejected()) std::printf("\nrejected: %s\n", r.c_str());
    return 0;
  }

 private:
  struct ParamDoc {
    std::string key, unit, type, def, doc;
    bool required = false;
  };
  static ParamDoc param_doc(const Json& e) {
    return {e.value("key", ""),  e.value("unit", ""),
            e.value("type", ""), e.contains("default") ? e["default"].dump() : "",
            e.value("doc", ""),  e.value("required", false)};
  }
  // Calls f(plugin, params or nullptr if its documentation is not a JSON array), by kind.
  template <class F>
  static void for_each_plugin(const PluginRegistry& reg, F f) {
    for (uint32_t k = CAVERN_KIND_VEHICLE; k <= CAVERN_KIND_PLANNER; ++k)
      for (const auto& p : reg.plugins()) {
        if (p.kind() != k) continue;
        const Json params =
            Json::parse(p.desc->params_doc ? p.desc->params_doc : "[]", nullptr, false);
        f(p, params.is_array() ? &params : nullptr);
      }
  }
  static void print_markdown(const PluginRegistry& reg) {
    auto cell = [](std::string t) {  // a table cell: | and newlines would end it
      std::string o;
      for (char c : t) {
        if (c == '|')
          o += "\\|";
        else
          o += c == '\n' ? ' ' : c;
      }
      return o;
    };
    for_each_plugin(reg, [&](const auto& p, const Json* params) {
      std::printf("\n#### `%s` (%s %s)\n\n%s\n", p.name().c_str(), kind_name(p.kind()),
                  p.desc->version, cell(p.desc->summary ? p.desc->summary : "").c_str());
      if (!params || params->empty()) {
        std::printf("\n%s\n", params ? "No params." : "(params documentation is not valid JSON)");
        return;
      }
      std::printf("\n| param | unit | type | default | meaning |\n|---|---|---|---|---|\n");
      for (const auto& e : *params) {
        const ParamDoc d = param_doc(e);
        std::printf("| `%s` | %s | %s | %s | %s |\n", d.key.c_str(), cell(d.unit).c_str(),
                    cell(d.type).c_str(), d.required ? "required" : cell(d.def).c_str(),
                    cell(d.doc).c_str());
      }
    });
    for (const auto& r : reg.rejected()) std::fprintf(stderr, "rejected: %s\n", r.c_str());
  }
  std::vector<std::string> extra_;
  bool json_ = false;
  bool markdown_ = false;
};

class CompareCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand(
        "compare", "run a campaign (scenarios x variants x seeds) and compare the variants");
    sub_->add_option("campaign", file_, "campaign JSON file");
    sub_->add_option("--out", opt_.out_dir, "comparison folder (default runs/compare-<name>)");
    sub_->add_option("--jobs", opt_.jobs, "runs in parallel (0 = cores)")
        ->check(CLI::NonNegativeNumber);
    sub_->add_option("--shard", shard_, "run only share I of N (I/N, 1-based), e.g. 2/4");
    sub_->add_option("--merge", merge_, "merge shard folders instead of running");
    sub_->add_option("--check", opt_.check_file, "expectations JSON: exit 1 if one is not met");
    sub_->add_option("--record", opt_.record_file,
                     "write the measured means into this expectations file's \"recorded\"");
    sub_->add_flag("--no-progress", no_progress_, "no progress bar");
  }
  int run() override {
    opt_.progress = !no_progress_;
    if (!shard_.empty()) {
      int i = 0, n = 0;
      char extra = 0;
      if (std::sscanf(shard_.c_str(), "%d/%d%c", &i, &n, &extra) != 2 || n < 1 || i < 1 || i > n)
        throw InputError("--shard " + shard_ + ": expected I/N with 1 <= I <= N");
      opt_.shard_index = i;
      opt_.shard_count = n;
    }
    if (!merge_.empty()) {
      if (!file_.empty()) throw InputError("--merge: give shard folders, not a campaign file");
      return merge_campaigns(merge_, opt_);
    }
    if (file_.empty()) throw InputError("compare: expected a campaign file or --merge DIR...");
    Campaign c = load_campaign(file_);
    return run_campaign(c, opt_);
  }

 private:
  std::string file_, shard_;
  std::vector<std::string> merge_;
  CompareOptions opt_;
  bool no_progress_ = false;
};

class CavegenCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand("cavegen",
                              "generate a cave or a primitive world as a PLY mesh "
                              "(+ .json sidecar and .free ground-truth grid)");
    sub_->add_option("--preset", preset_, "paper | small | wall | corridor | box_room")->required();
    sub_->add_option("--seed", seed_, "generator seed")->check(CLI::NonNegativeNumber);
    sub_->add_option("--out", out_, "output PLY file")->required();
  }
  int run() override {
    cavegen::Result r = cavegen::generate(preset_, static_cast<uint64_t>(seed_), out_);
    std::printf(
        "%s seed %llu: %zu triangles, %.1f MB, %.1f s; footprint %.0f x %.0f m, "
        "tunnels %.0f m, widths %.2f..%.2f m, heights %.2f..%.2f m, %zu free voxels; "
        "entrance->exit %s\n",
        r.preset.c_str(), static_cast<unsigned long long>(r.seed), r.triangles,
        static_cast<double>(r.ply_bytes) / 1e6, r.seconds, r.footprint_max[0] - r.footprint_min[0],
        r.footprint_max[1] - r.footprint_min[1], r.tunnel_length_m, r.min_width_m, r.max_width_m,
        r.height_min_m, r.height_max_m, r.free_voxels,
        r.entrance_to_exit ? "connected" : "NOT connected");
    std::printf("wrote %s, %s, %s\n", r.ply_path.c_str(), r.json_path.c_str(), r.free_path.c_str());
    return 0;
  }

 private:
  std::string preset_, out_;
  long seed_ = 1;
};

class BenchCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand("bench",
                              "measure sensing costs (lidar); filter and mapping "
                              "benchmarks are Google Benchmark programs (see README)");
    sub_->add_option("what", what_, "lidar | all")->check(CLI::IsMember({"lidar", "all"}));
    sub_->add_option("--mesh", opt_.mesh,
                     "mesh to scan in (default: the paper cave, generated "
                     "and cached on first use)");
    sub_->add_option("--scans", opt_.scans, "scans per method")->check(CLI::PositiveNumber);
    sub_->add_option("--threads", opt_.threads, "threads for the parallel caster (0 = all)");
    sub_->add_flag("--json", json_, "print JSON");
  }
  int run() override {
    if (opt_.mesh.empty()) opt_.mesh = ensure_cave("paper", 1).ply;
    BenchLidarResult r = bench_lidar(opt_);
    std::printf("%s\n", json_ ? r.json().c_str() : r.text().c_str());
    return 0;
  }

 private:
  std::string what_ = "lidar";
  BenchLidarOptions opt_;
  bool json_ = false;
};

}  // namespace

std::vector<std::unique_ptr<Command>> make_commands() {
  std::vector<std::unique_ptr<Command>> v;
  v.push_back(std::make_unique<RunCommand>());
  v.push_back(std::make_unique<ValidateCommand>());
  v.push_back(std::make_unique<PluginsCommand>());
  v.push_back(std::make_unique<CompareCommand>());
  v.push_back(std::make_unique<CavegenCommand>());
  v.push_back(std::make_unique<BenchCommand>());
#ifdef CAVERN_HAS_VIEWER
  viewer::register_commands(v);
#endif
  return v;
}

}  // namespace cavern
