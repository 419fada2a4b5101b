#include "campaign/report.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "core/errors.hpp"

namespace cavern {
namespace fs = std::filesystem;

namespace {

// Metrics that depend on the machine's speed: shown in comparison.md and .csv only.
const std::vector<std::string> kTimingMetrics = {"filter_call_us/p50", "filter_call_us/p99", "rtf"};

bool collided(const Json& s) {
  auto it = s.find("collided");
  return it != s.end() && it->is_boolean() && it->get<bool>();
}

std::string run_key(const std::string& s, const std::string& v) { return s + "/" + v; }

std::string failure_file(const CampaignRun& r) {
  return "failures/" + r.scenario + "__" + r.variant + "__seed-" + std::to_string(r.seed) + ".json";
}

// A summary value by "key" or "key/sub"; NaN when absent or null.
double metric(const Json& s, const std::string& name) {
  const Json* j = &s;
  std::stringstream ss(name);
  for (std::string part; std::getline(ss, part, '/');) {
    if (!j->is_object() || !j->contains(part)) return NAN;
    j = &(*j)[part];
  }
  if (j->is_boolean()) return j->get<bool>() ? 1.0 : 0.0;
  return j->is_number() ? j->get<double>() : NAN;
}

Stats stats(const std::vector<double>& v) {
  Stats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.min = s.max = v[0];
  double sum = 0;
  for (double x : v) {
    sum += x;
    s.min = std::min(s.min, x);
    s.max = std::max(s.max, x);
  }
  s.mean = sum / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  return s;
}

std::string fmt(double v, int prec = 3) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

std::string cell(const ReportRow& row, const std::string& m) {
  auto it = row.metrics.find(m);
  if (it == row.metrics.end() || it->second.count == 0) return "-";
  const Stats& s = it->second;
  if (s.count == 1) return fmt(s.mean);
  return fmt(s.mean) + " ± " + fmt(s.std, 2) + " [" + fmt(s.min) + ", " + fmt(s.max) + "]";
}

Json stats_json(const Stats& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"std", s.std}, {"min", s.min}, {"max", s.max}};
}

}  // namespace

const std::vector<std::string>& report_metrics() {
  static const std::vector<std::string> m = {
      "min_clearance_m", "min_cloud_distance_m", "min_barrier",       "mean_desired_speed_mps",
      "mean_speed_mps",  "max_speed_mps",        "intervention_mean", "coverage",
      "explored_time_s", "distance_flown_m",     "plugin_faults",     "sim_time_s",
      "outside_cave_s",  "barrier_negative_share",
      // where h_T went below 0, by cause (summary.json's barrier_change_m)
      "barrier_change_m/scan/entries", "barrier_change_m/blend/entries",
      "barrier_change_m/backup/entries"};
  return m;
}

Report aggregate(const Campaign& c, const std::string& out_dir) {
  Report rep;
  rep.campaign = c;
  const fs::path out(out_dir);
  for (const auto& r : rep.campaign.runs) {
    RunRecord rec;
    rec.run = &r;
    const fs::path sum = out / r.rel_dir() / "summary.json";
    const fs::path fail = out / failure_file(r);
    if (fs::exists(sum)) {
      rec.status = "ok";
      rec.summary = read_json_file(sum.string());
    } else if (fs::exists(fail)) {
      rec.status = "failed";
      rec.reason = read_json_file(fail.string()).value("reason", "unknown");
    } else {
      rec.status = "missing";
    }
    rep.runs.push_back(rec);
  }
  // Rows in campaign order.
  std::vector<std::string> order;
  std::map<std::string, ReportRow> rows;
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  for (const auto& rec : rep.runs) {
    const std::string k = run_key(rec.run->scenario, rec.run->variant);
    if (!rows.count(k)) {
      order.push_back(k);
      rows[k].scenario = rec.run->scenario;
      rows[k].variant = rec.run->variant;
    }
    ReportRow& row = rows[k];
    ++row.runs;
    if (rec.status == "failed") ++row.failed;
    if (rec.status == "missing") ++row.missing;
    if (rec.status != "ok") continue;
    ++row.ok;
    if (collided(rec.summary)) ++row.collided;
    std::vector<std::string> all = report_metrics();
    all.insert(all.end(), kTimingMetrics.begin(), kTimingMetrics.end());
    for (const auto& m : all) {
      double v = metric(rec.summary, m);
      if (std::isfinite(v)) values[k][m].push_back(v);
    }
  }
  for (const auto& k : order) {
    ReportRow row = rows[k];
    row.collision_p_upper95 = clopper_pearson_upper(row.collided, row.ok);
    for (const auto& [m, v] : values[k]) row.metrics[m] = stats(v);
    rep.rows.push_back(row);
  }

  // comparison.json (no timing)
  Json runs = Json::array();
  for (const auto& rec : rep.runs) {
    Json s = rec.summary;
    if (s.is_object())
      for (const char* t : {"wall_time_s", "rtf", "cpu_s", "filter_call_us"}) s.erase(t);
    runs.push_back({{"scenario", rec.run->scenario},
                    {"variant", rec.run->variant},
                    {"seed", rec.run->seed},
                    {"status", rec.status},
                    {"reason", rec.reason},
                    {"dir", rec.run->rel_dir()},
                    {"summary", s}});
  }
  Json table = Json::array();
  for (const auto& row : rep.rows) {
    Json metrics = Json::object();
    for (const auto& m : report_metrics())
      if (row.metrics.count(m)) metrics[m] = stats_json(row.metrics.at(m));
    table.push_back({{"scenario", row.scenario},
                     {"variant", row.variant},
                     {"runs", row.runs},
                     {"ok", row.ok},
                     {"failed", row.failed},
                     {"missing", row.missing},
                     {"collided", row.collided},
                     {"collision_p_upper95", row.collision_p_upper95},
                     {"metrics", metrics}});
  }
  rep.json = {{"campaign", c.name}, {"runs", runs}, {"table", table}};

  // comparison.csv: one row per run
  std::ostringstream csv;
  csv << "scenario,variant,seed,status,collided";
  std::vector<std::string> cols = report_metrics();
  cols.insert(cols.end(), kTimingMetrics.begin(), kTimingMetrics.end());
  for (const auto& m : cols) csv << ',' << m;
  csv << ",reason\n";
  for (const auto& rec : rep.runs) {
    csv << rec.run->scenario << ',' << rec.run->variant << ',' << rec.run->seed << ',' << rec.status
        << ',';
    if (rec.status == "ok") csv << (collided(rec.summary) ? 1 : 0);
    for (const auto& m : cols) {
      csv << ',';
      if (rec.status == "ok") {
        double v = metric(rec.summary, m);
        if (std::isfinite(v)) csv << format_double(v);
      }
    }
    std::string reason = rec.reason;
    for (char& ch : reason)
      if (ch == ',' || ch == '"' || ch == '\n') ch = ' ';
    csv << ',' << reason << '\n';
  }
  rep.csv = csv.str();

  // comparison.md: one table per scenario
  std::ostringstream md;
  md << "# Campaign " << c.name << "\n\n";
  md << "Cells are mean ± std [min, max] over seeds. P(coll) is the exact one-sided 95% upper "
        "bound (Clopper-Pearson) on the collision probability. CPU is the filter chain's "
        "median wall time per control tick (machine dependent).\n";
  std::string cur;
  for (const auto& row : rep.rows) {
    if (row.scenario != cur) {
      cur = row.scenario;
      md << "\n## " << cur << "\n\n";
      md << "| variant | runs | collided | P(coll) ≤ | min clearance m | min cloud dist m | "
            "min h_T m | mean v_des m/s | mean v m/s | intervention | coverage | explored s | "
            "outside cave s | filter µs |\n";
      md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    }
    md << "| " << row.variant << " | " << row.ok;
    if (row.failed || row.missing)
      md << " (" << row.failed << " failed"
         << (row.missing ? ", " + std::to_string(row.missing) + " missing" : "") << ")";
    md << " | " << row.collided << " | " << fmt(row.collision_p_upper95, 2) << " | "
       << cell(row, "min_clearance_m") << " | " << cell(row, "min_cloud_distance_m") << " | "
       << cell(row, "min_barrier") << " | " << cell(row, "mean_desired_speed_mps") << " | "
       << cell(row, "mean_speed_mps") << " | " << cell(row, "intervention_mean") << " | "
       << cell(row, "coverage") << " | " << cell(row, "explored_time_s") << " | "
       << cell(row, "outside_cave_s") << " | "
       << (row.metrics.count("filter_call_us/p50") ? fmt(row.metrics.at("filter_call_us/p50").mean)
                                                   : "-")
       << " |\n";
  }
  bool any_fail = false;
  for (const auto& rec : rep.runs)
    if (rec.status == "failed") {
      if (!any_fail) md << "\n## Failed runs\n\n";
      any_fail = true;
      md << "- " << rec.run->scenario << " / " << rec.run->variant << " / seed " << rec.run->seed
         << ": " << rec.reason << "\n";
    }
  rep.markdown = md.str();
  return rep;
}

void write_report(const Report& r, const std::string& out_dir) {
  const fs::path out(out_dir);
  write_file_atomic((out / "comparison.json").string(), r.json.dump(2) + "\n");
  write_file_atomic((out / "comparison.csv").string(), r.csv);
  write_file_atomic((out / "comparison.md").string(), r.markdown);
}

namespace {

bool matches(const Json& rule, const char* key, const std::string& value) {
  if (!rule.contains(key)) return true;
  const Json& v = rule[key];
  if (v.is_string()) return v == "*" || v == value;
  if (v.is_array())
    for (const auto& e : v)
      if (e.is_string() && e == value) return true;
  return false;
}

}  // namespace

std::vector<std::string> check_expectations(const Report& r, const std::string& file) {
  Json e = read_json_file(file);
  std::vector<std::string> out;
  if (!e.is_object()) throw InputError(located(file, "/", "expected an object"));
  for (auto it = e.begin(); it != e.end(); ++it)
    if (it.key() != "rules" && it.key() != "recorded" && it.key() != "tolerance" &&
        it.key() != "description")
      throw InputError(located(file, "/" + it.key(),
                               "unknown key (known: description, rules, recorded, tolerance)"));
  const Json rules = e.value("rules", Json::array());
  for (size_t i = 0; i < rules.size(); ++i) {
    const Json& rule = rules[i];
    const std::string ptr = "/rules/" + std::to_string(i);
    for (auto it = rule.begin(); it != rule.end(); ++it) {
      static const std::set<std::string> known = {"scenario",
                                                  "variant",
                                                  "max_collisions",
                                                  "min_collisions",
                                                  "min_cloud_distance_m",
                                                  "min_clearance_m",
                                                  "min_barrier",
                                                  "min_coverage",
                                                  "max_failed",
                                                  "why"};
      if (!known.count(it.key()))
        throw InputError(located(file, ptr + "/" + it.key(), "unknown rule key"));
    }
    bool matched = false;
    for (const auto& row : r.rows) {
      if (!matches(rule, "scenario", row.scenario) || !matches(rule, "variant", row.variant))
        continue;
      matched = true;
      const std::string who = row.scenario + "/" + row.variant;
      if (rule.contains("max_collisions") && row.collided > rule["max_collisions"].get<int>())
        out.push_back(who + ": " + std::to_string(row.collided) + " collisions, at most " +
                      rule["max_collisions"].dump() + " expected");
      if (rule.contains("min_collisions") && row.collided < rule["min_collisions"].get<int>())
        out.push_back(who + ": " + std::to_string(row.collided) + " collisions, at least " +
                      rule["min_collisions"].dump() + " expected (the gate must be able to fail)");
      const int max_failed = rule.value("max_failed", 0);
      if (row.failed + row.missing > max_failed)
        out.push_back(who + ": " + std::to_string(row.failed + row.missing) +
                      " failed or missing runs");
      // Per-run lower bounds: rule key -> summary.json key.
      static const std::pair<const char*, const char*> kPerRun[] = {
          {"min_cloud_distance_m", "min_cloud_distance_m"},
          {"min_clearance_m", "min_clearance_m"},
          {"min_barrier", "min_barrier"},
          {"min_coverage", "coverage"}};
      for (const auto& [key, m] : kPerRun) {
        if (!rule.contains(key)) continue;
        const double bound = rule[key].get<double>();
        for (const auto& rec : r.runs) {
          if (rec.status != "ok" || rec.run->scenario != row.scenario ||
              rec.run->variant != row.variant)
            continue;
          double v = metric(rec.summary, m);
          if (!std::isfinite(v) || v < bound)
            out.push_back(who + " seed " + std::to_string(rec.run->seed) + ": " + m + " = " +
                          (std::isfinite(v) ? fmt(v, 4) : std::string("null")) + ", at least " +
                          fmt(bound, 4) + " expected");
        }
      }
    }
    if (!matched) out.push_back(ptr + ": the rule matches no scenario/variant of the campaign");
  }
  const Json rec = e.value("recorded", Json::object());
  const Json tol = e.value("tolerance", Json::object());
  for (auto it = rec.begin(); it != rec.end(); ++it) {
    const ReportRow* row = nullptr;
    for (const auto& rr : r.rows)
      if (run_key(rr.scenario, rr.variant) == it.key()) row = &rr;
    if (!row) {
      out.push_back("recorded " + it.key() + ": not in the campaign");
      continue;
    }
    for (auto m = it->begin(); m != it->end(); ++m) {
      if (!tol.contains(m.key())) continue;
      auto s = row->metrics.find(m.key());
      double now = s == row->metrics.end() ? NAN : s->second.mean;
      double was = m->is_number() ? m->get<double>() : NAN;
      double t = tol[m.key()].get<double>();
      if (!(std::fabs(now - was) <= t))
        out.push_back(it.key() + ": " + m.key() + " = " + fmt(now, 4) + ", recorded " +
                      fmt(was, 4) + " ± " + fmt(t, 3));
    }
  }
  return out;
}

void record_expectations(const Report& r, const std::string& file) {
  Json e = fs::exists(file) ? read_json_file(file) : Json::object();
  Json rec = Json::object();
  for (const auto& row : r.rows) {
    Json m = Json::object();
    for (const char* k : {"mean_speed_mps", "intervention_mean", "mean_desired_speed_mps"})
      if (row.metrics.count(k)) m[k] = std::round(row.metrics.at(k).mean * 1e4) / 1e4;
    rec[run_key(row.scenario, row.variant)] = m;
  }
  e["recorded"] = rec;
  if (!e.contains("tolerance"))
    e["tolerance"] = {{"mean_speed_mps", 0.15}, {"intervention_mean", 0.1}};
  write_file_atomic(file, e.dump(2) + "\n");
}

}  // namespace cavern
