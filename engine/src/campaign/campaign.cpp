#include "campaign/campaign.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "campaign/report.hpp"
#include "core/errors.hpp"
#include "core/scenario.hpp"

namespace cavern {
namespace fs = std::filesystem;

std::string CampaignRun::rel_dir() const {
  return "runs/" + scenario + "/" + variant + "/seed-" + std::to_string(seed);
}

double clopper_pearson_upper(int k, int n, double conf) {
  if (n <= 0) return 1.0;
  if (k >= n) return 1.0;
  const double alpha = 1.0 - conf;
  // P(X <= k | n, p) decreases in p: bisect for the p where it equals alpha.
  auto cdf = [&](double p) {
    double sum = 0.0;
    double logc = 0.0;  // log C(n, i)
    for (int i = 0; i <= k; ++i) {
      if (i > 0)
        logc += std::log(static_cast<double>(n - i + 1)) - std::log(static_cast<double>(i));
      sum += std::exp(logc + i * std::log(p) + (n - i) * std::log1p(-p));
    }
    return sum;
  };
  if (k == 0) return 1.0 - std::pow(alpha, 1.0 / n);
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 200; ++it) {
    double mid = 0.5 * (lo + hi);
    if (cdf(mid) > alpha)
      lo = mid;
    else
      hi = mid;
  }
  return hi;
}

namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// FNV-1a of a run's inputs, as 16 hex digits plus the version and seed in clear.
std::string fmt_key(const std::string& scenario_bytes, const std::string& patch, int seed) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xff) * 1099511628211ull;  // separator
  };
  mix(scenario_bytes);
  mix(patch);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%016llx seed %d cavern %s\n",
                static_cast<unsigned long long>(h), seed, CAVERN_VERSION);
  return buf;
}

std::string self_exe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("cavern") : p.string();
}

std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  auto pos = t.rfind('\n');
  std::string l = pos == std::string::npos ? t : t.substr(pos + 1);
  // Progress lines use carriage returns: keep what follows the last one.
  auto cr = l.rfind('\r');
  return cr == std::string::npos ? l : l.substr(cr + 1);
}

std::string run_id(const CampaignRun& r) {
  return r.scenario + "__" + r.variant + "__seed-" + std::to_string(r.seed);
}

Json run_list_json(const Campaign& c) {
  Json a = Json::array();
  for (const auto& r : c.runs)
    a.push_back({{"index", r.index},
                 {"scenario_file", r.scenario_file},
                 {"scenario", r.scenario},
                 {"variant", r.variant},
                 {"patch", r.patch},
                 {"seed", r.seed}});
  return a;
}

Campaign campaign_from_saved(const Json& j, const std::string& file) {
  Campaign c;
  c.file = file;
  c.name = j.at("name").get<std::string>();
  c.timeout_s = j.at("timeout_s").get<double>();
  for (const auto& r : j.at("runs")) {
    CampaignRun cr;
    cr.index = r.at("index").get<size_t>();
    cr.scenario_file = r.at("scenario_file").get<std::string>();
    cr.scenario = r.at("scenario").get<std::string>();
    cr.variant = r.at("variant").get<std::string>();
    cr.patch = r.at("patch");
    cr.seed = r.at("seed").get<int>();
    c.runs.push_back(cr);
  }
  return c;
}

void remove_partials(const fs::path& root) {
  std::error_code ec;
  if (!fs::exists(root, ec)) return;
  std::vector<fs::path> stale;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->path().filename().string().find(".partial-") != std::string::npos) {
      stale.push_back(it->path());
      it.disable_recursion_pending();
    }
  }
  for (const auto& p : stale) fs::remove_all(p, ec);
}

struct Child {
  pid_t pid = -1;
  const CampaignRun* run = nullptr;
  std::chrono::steady_clock::time_point start;
  std::string log;
};

const char* signal_name(int sig) {
  const char* s = sigabbrev_np(sig);
  return s ? s : "?";
}

class Progress {
 public:
  Progress(size_t total, bool enabled) : total_(total), enabled_(enabled && isatty(STDERR_FILENO)) {
    start_ = std::chrono::steady_clock::now();
  }
  void update(size_t done, size_t failed, size_t running) {
    if (!enabled_) return;
    double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const size_t fin = done + failed;
    double eta = fin > 0 ? el / static_cast<double>(fin) * static_cast<double>(total_ - fin) : 0;
    const int width = 30;
    int filled = total_ ? static_cast<int>(width * fin / total_) : width;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r[%s] %zu/%zu done, %zu failed, %zu running, ETA %s   ", bar.c_str(),
                 fin, total_, failed, running,
                 fin ? (std::to_string(static_cast<long>(eta)) + " s").c_str() : "?");
  }
  void finish() {
    if (enabled_) std::fprintf(stderr, "\n");
  }

 private:
  size_t total_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
};

// Writes <out>/failures/<id>.json atomically.
void record_failure(const fs::path& out, const CampaignRun& r, const std::string& reason) {
  fs::create_directories(out / "failures");
  Json j{{"scenario", r.scenario}, {"variant", r.variant}, {"seed", r.seed}, {"reason", reason}};
  write_file_atomic((out / "failures" / (run_id(r) + ".json")).string(), j.dump(2) + "\n");
}

pid_t spawn(const CampaignRun& r, const fs::path& out, const std::string& patch_file, int threads,
            const std::string& log) {
  const std::string exe = self_exe();
  const std::string run_dir = (out / r.rel_dir()).string();
  std::vector<std::string> args = {
      exe,         "run",     r.scenario_file, "--seed",    std::to_string(r.seed),
      "--out",     run_dir,   "--quiet",       "--threads", std::to_string(threads),
      "--variant", r.variant, "--patch",       patch_file};
  pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    // The run dies with the campaign (even on SIGKILL): no orphan finishes a run behind a
    // resumed campaign's back.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() == 1) _exit(1);
    int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The campaign's own binary through the magic link: it still works when the file was
    // replaced (a rebuild) while the campaign runs, and every run uses the same binary.
    execv("/proc/self/exe", argv.data());
    std::fprintf(stderr, "cannot exec %s: %s\n", exe.c_str(), std::strerror(errno));
    _exit(127);
  }
  if (pid > 0) setpgid(pid, pid);
  return pid;
}

}  // namespace

Campaign load_campaign(const std::string& path) {
  Json j = read_json_file(path);
  auto fail = [&](const std::string& ptr, const std::string& msg) {
    throw InputError(located(path, ptr, msg));
  };
  if (!j.is_object()) fail("/", "expected a campaign object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "name" && it.key() != "scenarios" && it.key() != "seeds" &&
        it.key() != "variants" && it.key() != "timeout_s" && it.key() != "description")
      fail("/" + it.key(),
           "unknown key (known: name, description, scenarios, seeds, variants, timeout_s)");
  Campaign c;
  c.file = path;
  if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty())
    fail("/name", "expected a non-empty string");
  c.name = j["name"].get<std::string>();
  if (j.contains("timeout_s")) {
    if (!j["timeout_s"].is_number() || !(j["timeout_s"].get<double>() > 0))
      fail("/timeout_s", "expected a positive number of seconds");
    c.timeout_s = j["timeout_s"].get<double>();
  }
  if (!j.contains("scenarios") || !j["scenarios"].is_array() || j["scenarios"].empty())
    fail("/scenarios", "expected a non-empty array of scenario files");
  if (!j.contains("seeds") || !j["seeds"].is_array() || j["seeds"].empty())
    fail("/seeds", "expected a non-empty array of seeds");
  std::vector<int> seeds;
  for (size_t i = 0; i < j["seeds"].size(); ++i) {
    const Json& s = j["seeds"][i];
    if (!s.is_number_integer() || s.get<long long>() < 0 || s.get<long long>() > 2000000000)
      fail("/seeds/" + std::to_string(i), "expected an integer in [0, 2000000000]");
    seeds.push_back(s.get<int>());
  }
  if (!j.contains("variants") || !j["variants"].is_object() || j["variants"].empty())
    fail("/variants", "expected an object of named merge patches");
  // Variants keep the order of the file.
  auto ordered = nlohmann::ordered_json::parse(read_all(path));
  std::vector<std::pair<std::string, Json>> variants;
  for (auto it = ordered["variants"].begin(); it != ordered["variants"].end(); ++it) {
    const std::string& name = it.key();
    if (name.empty() || name.find('/') != std::string::npos || name.find("__") != std::string::npos)
      fail("/variants/" + name, "expected a variant name without '/' or '__'");
    if (!it->is_object()) fail("/variants/" + name, "expected a merge patch (object)");
    variants.emplace_back(name, Json::parse(it->dump()));
  }
  const fs::path dir = fs::absolute(path).parent_path();
  std::set<std::string> names;
  for (size_t si = 0; si < j["scenarios"].size(); ++si) {
    const std::string ptr = "/scenarios/" + std::to_string(si);
    if (!j["scenarios"][si].is_string()) fail(ptr, "expected a scenario file path");
    fs::path sp = fs::path(j["scenarios"][si].get<std::string>());
    if (sp.is_relative()) sp = dir / sp;
    const std::string sfile = sp.lexically_normal().string();
    Json base;
    try {
      base = read_json_file(sfile);
    } catch (const InputError& e) {
      fail(ptr, e.what());
    }
    std::string sname;
    for (const auto& [vname, patch] : variants) {
      Json doc = base;
      merge_patch(doc, patch);
      try {
        Scenario sc = parse_scenario(doc, sfile);
        sname = sc.name;
      } catch (const InputError& e) {
        fail("/variants/" + vname, std::string("on ") + sfile + ": " + e.what());
      }
    }
    if (!names.insert(sname).second) fail(ptr, "scenario name '" + sname + "' appears twice");
    for (const auto& [vname, patch] : variants)
      for (int seed : seeds) {
        CampaignRun r;
        r.index = c.runs.size();
        r.scenario_file = sfile;
        r.scenario = sname;
        r.variant = vname;
        r.patch = patch;
        r.seed = seed;
        c.runs.push_back(r);
      }
  }
  return c;
}

namespace {

int finish(const Campaign& c, const fs::path& out, const CompareOptions& opt) {
  Report rep = aggregate(c, out.string());
  write_report(rep, out.string());
  std::printf("%s", rep.markdown.c_str());
  std::printf("\nresults: %s/comparison.md (also .csv, .json)\n", out.string().c_str());
  int code = 0;
  if (!opt.check_file.empty()) {
    std::vector<std::string> violations = check_expectations(rep, opt.check_file);
    if (violations.empty()) {
      std::printf("expectations (%s): all met\n", opt.check_file.c_str());
    } else {
      std::printf("expectations (%s): %zu not met\n", opt.check_file.c_str(), violations.size());
      for (const auto& v : violations) std::printf("  FAIL %s\n", v.c_str());
      code = 1;
    }
  }
  if (!opt.record_file.empty()) record_expectations(rep, opt.record_file);
  return code;
}

}  // namespace

int run_campaign(const Campaign& c, const CompareOptions& opt) {
  const fs::path out =
      fs::absolute(opt.out_dir.empty() ? "runs/compare-" + c.name : opt.out_dir).lexically_normal();
  fs::create_directories(out / "logs");
  fs::create_directories(out / "patches");
  {
    Json saved{{"name", c.name},
               {"file", fs::absolute(c.file).string()},
               {"timeout_s", c.timeout_s},
               {"shard", {{"index", opt.shard_index}, {"count", opt.shard_count}}},
               {"runs", run_list_json(c)}};
    write_file_atomic((out / "campaign.json").string(), saved.dump(2) + "\n");
  }
  remove_partials(out / "runs");

  std::vector<const CampaignRun*> mine;
  for (const auto& r : c.runs)
    if (static_cast<int>(r.index % static_cast<size_t>(opt.shard_count)) == opt.shard_index - 1)
      mine.push_back(&r);
  std::map<std::string, std::string> patch_files;
  for (const auto* r : mine) {
    if (patch_files.count(r->variant)) continue;
    std::string pf = (out / "patches" / (r->variant + ".json")).string();
    write_file_atomic(pf, r->patch.dump(2) + "\n");
    patch_files[r->variant] = pf;
  }

  // A finished run (or recorded failure) counts on resume only if it was made from the same
  // inputs: the key (scenario file bytes, variant patch, seed, cavern version) is written to
  // keys/<run>.key before the run starts and compared here. A run whose scenario or patch changed
  // since is removed and run again, instead of silently reusing stale results.
  fs::create_directories(out / "keys");
  // Keys computed once per run, each scenario file read once.
  std::map<size_t, std::string> keys;
  {
    std::map<std::string, std::string> bytes;
    for (const auto* r : mine) {
      auto [it, fresh] = bytes.try_emplace(r->scenario_file);
      if (fresh) it->second = read_all(r->scenario_file);
      keys[r->index] = fmt_key(it->second, r->patch.dump(), r->seed);
    }
  }
  auto key_of = [&](const CampaignRun& r) -> const std::string& { return keys.at(r.index); };
  auto key_path = [&](const CampaignRun& r) { return out / "keys" / (run_id(r) + ".key"); };
  auto is_done = [&](const CampaignRun& r) {
    const bool have = fs::exists(out / r.rel_dir() / "summary.json") ||
                      fs::exists(out / "failures" / (run_id(r) + ".json"));
    if (!have) return false;
    if (fs::exists(key_path(r)) && read_all(key_path(r).string()) == key_of(r)) return true;
    std::error_code ec;
    fs::remove_all(out / r.rel_dir(), ec);
    fs::remove(out / "failures" / (run_id(r) + ".json"), ec);
    return false;
  };
  std::vector<const CampaignRun*> pending;
  size_t done = 0, failed = 0;
  for (const auto* r : mine) {
    if (is_done(*r)) {
      if (fs::exists(out / "failures" / (run_id(*r) + ".json")))
        ++failed;
      else
        ++done;
    } else {
      pending.push_back(r);
    }
  }
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int jobs = opt.jobs > 0 ? opt.jobs : cores;
  const int threads = std::max(1, cores / jobs);
  std::fprintf(stderr, "%s: %zu runs in this shard, %zu already finished, %zu to run, %d jobs\n",
               c.name.c_str(), mine.size(), done + failed, pending.size(), jobs);

  Progress bar(mine.size(), opt.progress);
  std::vector<Child> running;
  size_t next = 0;
  bar.update(done, failed, 0);
  while (next < pending.size() || !running.empty()) {
    while (next < pending.size() && static_cast<int>(running.size()) < jobs) {
      const CampaignRun* r = pending[next++];
      fs::create_directories((out / r->rel_dir()).parent_path());
      Child ch;
      ch.run = r;
      ch.log = (out / "logs" / (run_id(*r) + ".log")).string();
      write_file_atomic(key_path(*r).string(), key_of(*r));  // before the run can finish
      ch.pid = spawn(*r, out, patch_files[r->variant], threads, ch.log);
      ch.start = std::chrono::steady_clock::now();
      if (ch.pid < 0) {
        record_failure(out, *r, "cannot start a child process");
        ++failed;
        continue;
      }
      running.push_back(ch);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (size_t i = 0; i < running.size();) {
      Child& ch = running[i];
      int status = 0;
      pid_t w = waitpid(ch.pid, &status, WNOHANG);
      std::string reason;
      bool ended = false;
      if (w == ch.pid) {
        ended = true;
        if (WIFEXITED(status)) {
          int code = WEXITSTATUS(status);
          if (code == 0 && fs::exists(out / ch.run->rel_dir() / "summary.json")) {
            reason.clear();
          } else {
            std::string line = last_line(read_all(ch.log));
            reason =
                (code == 2 ? "bad input: " : "exit code " + std::to_string(code) + ": ") + line;
          }
        } else if (WIFSIGNALED(status)) {
          reason = "crashed with signal " + std::to_string(WTERMSIG(status)) + " (SIG" +
                   signal_name(WTERMSIG(status)) + ")";
        }
      } else {
        double el =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - ch.start).count();
        if (el > c.timeout_s) {
          kill(-ch.pid, SIGKILL);
          waitpid(ch.pid, &status, 0);
          ended = true;
          reason = "timed out after " + std::to_string(static_cast<long>(c.timeout_s)) + " s";
        }
      }
      if (!ended) {
        ++i;
        continue;
      }
      if (reason.empty()) {
        ++done;
      } else {
        // The child may have left its work folder behind: a run folder is complete or absent.
        std::error_code ec;
        fs::path partial = out / ch.run->rel_dir();
        partial += ".partial-" + std::to_string(ch.pid);
        fs::remove_all(partial, ec);
        fs::remove_all(out / ch.run->rel_dir(), ec);
        record_failure(out, *ch.run, reason);
        ++failed;
      }
      running.erase(running.begin() + static_cast<long>(i));
      bar.update(done, failed, running.size());
    }
  }
  bar.finish();
  return finish(c, out, opt);
}

int merge_campaigns(const std::vector<std::string>& dirs, const CompareOptions& opt) {
  if (dirs.empty()) throw InputError("--merge: expected at least one shard folder");
  std::optional<Campaign> c;
  const fs::path out =
      fs::absolute(opt.out_dir.empty() ? "runs/compare-merged" : opt.out_dir).lexically_normal();
  for (const auto& d : dirs) {
    const std::string cj = (fs::path(d) / "campaign.json").string();
    Json j = read_json_file(cj);
    Campaign ci = campaign_from_saved(j, cj);
    if (!c) {
      c = ci;
    } else if (ci.name != c->name || run_list_json(ci) != run_list_json(*c)) {
      throw InputError(located(cj, "", "not a shard of campaign '" + c->name + "'"));
    }
  }
  fs::create_directories(out);
  for (const auto& d : dirs) {
    const fs::path src = fs::absolute(d);
    if (fs::equivalent(src, out)) continue;
    std::error_code ec;
    for (const char* sub : {"runs", "failures", "logs", "patches"})
      if (fs::exists(src / sub))
        fs::copy(src / sub, out / sub,
                 fs::copy_options::recursive | fs::copy_options::overwrite_existing, ec);
    if (ec) throw RuntimeError(located(src.string(), "", "cannot copy shard: " + ec.message()));
  }
  remove_partials(out / "runs");
  Json saved{{"name", c->name},
             {"file", c->file},
             {"timeout_s", c->timeout_s},
             {"shard", {{"index", 1}, {"count", 1}}},
             {"runs", run_list_json(*c)}};
  write_file_atomic((out / "campaign.json").string(), saved.dump(2) + "\n");
  return finish(*c, out, opt);
}

}  // namespace cavern
