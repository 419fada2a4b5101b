// `cavern compare`: isolation of faulty runs, resumption, --jobs independence, sharding.
#include "campaign/campaign.hpp"
#include "campaign/report.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "test_util.hpp"

namespace cavern::test {
namespace {

using Json = nlohmann::json;

// A small campaign on the point-mass vehicle: cheap runs, real disturbance.
void write_campaign(const TempDir& dir, const Json& variants, std::vector<int> seeds = {1, 2},
                    double timeout_s = 20) {
  write_text(dir / "s1.json", Json::parse(R"({
    "name": "pm_a", "duration_s": 2,
    "vehicle": {"plugin": "point_mass", "params": {}},
    "planner": {"plugin": "constant_velocity", "params": {"velocity_mps": [1, 0, 0]}},
    "uncertainty": {"disturbance": {"model": "bounded_random", "max_force_n": 1.0}}})")
                                  .dump());
  Json s2 = Json::parse(read_text(dir / "s1.json"));
  s2["name"] = "pm_b";
  s2["planner"]["params"]["velocity_mps"] = {0, 2, 0};
  s2["plugin_path"] = {CAVERN_FIXTURE_DIR};
  Json s1 = Json::parse(read_text(dir / "s1.json"));
  s1["plugin_path"] = {CAVERN_FIXTURE_DIR};
  write_text(dir / "s1.json", s1.dump());
  write_text(dir / "s2.json", s2.dump());
  Json c{{"name", "t"},
         {"scenarios", {"s1.json", "s2.json"}},
         {"seeds", seeds},
         {"timeout_s", timeout_s},
         {"variants", variants}};
  write_text(dir / "c.json", c.dump(2));
}

Json basic_variants() {
  return Json::parse(R"({
    "pass": {"filters": [{"plugin": "passthrough", "params": {}}]},
    "none": {"filters": []}})");
}

TEST(Campaign, FaultyPluginsFailTheirRunsOnly) {
  TempDir dir;
  Json v = basic_variants();
  v["segv"] = {{"filters", {{{"plugin", "filter_segv"}, {"params", Json::object()}}}}};
  v["hang"] = {{"filters", {{{"plugin", "filter_hang"}, {"params", Json::object()}}}}};
  v["throws"] = {{"filters", {{{"plugin", "filter_throws"}, {"params", Json::object()}}}}};
  write_campaign(dir, v, {1}, /*timeout_s=*/4);
  CliResult r = run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "out") +
                           "' --jobs 2 --no-progress");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  Json j = Json::parse(read_text(dir / "out/comparison.json"));
  int ok = 0, failed = 0;
  for (const auto& run : j["runs"]) {
    const std::string var = run["variant"];
    if (var == "segv") {
      EXPECT_EQ(run["status"], "failed");
      EXPECT_EQ(run["reason"], "crashed with signal 11 (SIGSEGV)");
    } else if (var == "hang") {
      EXPECT_EQ(run["status"], "failed");
      EXPECT_EQ(run["reason"], "timed out after 4 s");
    } else {
      // A filter that throws is absorbed by the engine: the run finishes with faults counted.
      EXPECT_EQ(run["status"], "ok") << run;
      if (var == "throws") {
        EXPECT_GT(run["summary"]["plugin_faults"].get<int>(), 0);
      }
    }
    run["status"] == "ok" ? ++ok : ++failed;
    // A failed run leaves no folder.
    if (run["status"] == "failed") {
      EXPECT_FALSE(fs::exists(dir / ("out/" + run["dir"].get<std::string>())));
    }
  }
  EXPECT_EQ(ok, 6);
  EXPECT_EQ(failed, 4);
  EXPECT_NE(r.out.find("| segv | 0 (1 failed) |"), std::string::npos) << r.out;
}

TEST(Campaign, JobsDoNotChangeTheResults) {
  TempDir dir;
  write_campaign(dir, basic_variants());
  ASSERT_EQ(
      run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "j1") + "' --jobs 1").code,
      0);
  ASSERT_EQ(
      run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "j2") + "' --jobs 2").code,
      0);
  EXPECT_EQ(read_text(dir / "j1/comparison.json"), read_text(dir / "j2/comparison.json"));
}

TEST(Campaign, KilledMidwayResumesWithoutRedoingFinishedRuns) {
  TempDir dir;
  write_campaign(dir, basic_variants(), {1, 2, 3});
  const std::string cmd =
      "compare '" + (dir / "c.json") + "' --out '" + (dir / "out") + "' --jobs 1";
  ASSERT_EQ(
      run_cavern(cmd.substr(0, cmd.find(" --out")) + " --out '" + (dir / "ref") + "' --jobs 2")
          .code,
      0);
  pid_t pid = fork();
  if (pid == 0) {
    execl(CAVERN_BIN, CAVERN_BIN, "compare", (dir / "c.json").c_str(), "--out",
          (dir / "out").c_str(), "--jobs", "1", "--no-progress", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until two runs have finished, then kill the campaign without warning.
  // The campaign renames and removes run folders while this walks them: a walk that meets a
  // vanished entry counts 0 and the poll below walks again (the error_code form, so no
  // filesystem_error escapes). After the kill nothing moves, so the last count is whole.
  auto count_done = [&] {
    int n = 0;
    std::error_code ec;
    if (!fs::exists(dir.path() / "out/runs", ec)) return 0;
    fs::recursive_directory_iterator it(dir.path() / "out/runs", ec), end;
    for (; !ec && it != end; it.increment(ec))
      if (it->path().filename() == "summary.json") ++n;
    return ec ? 0 : n;
  };
  auto t0 = std::chrono::steady_clock::now();
  while (count_done() < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let the child run die too
  const int finished_before = count_done();
  ASSERT_GE(finished_before, 2);
  ASSERT_LT(finished_before, 12) << "the campaign finished before it could be killed";
  // Remember the finished runs' files to prove they are not redone.
  std::map<std::string, fs::file_time_type> stamps;
  for (const auto& e : fs::recursive_directory_iterator(dir.path() / "out/runs"))
    if (e.path().filename() == "summary.json")
      stamps[e.path().string()] = fs::last_write_time(e.path());
  CliResult r = run_cavern(cmd);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find(std::to_string(finished_before) + " already finished"), std::string::npos)
      << r.err;
  for (const auto& [p, t] : stamps) EXPECT_EQ(fs::last_write_time(p), t) << p << " was redone";
  for (const auto& e : fs::recursive_directory_iterator(dir.path() / "out"))
    EXPECT_EQ(e.path().string().find(".partial-"), std::string::npos) << e.path();
  EXPECT_EQ(read_text(dir / "out/comparison.json"), read_text(dir / "ref/comparison.json"));
}

// Resuming into a folder whose runs were made from other inputs reruns them: the scenario
// file changed (s1's speed), so s1's runs are redone and s2's are kept.
TEST(Campaign, ResumeRerunsRunsWhoseInputsChanged) {
  TempDir dir;
  write_campaign(dir, basic_variants(), {1});
  const std::string cmd = "compare '" + (dir / "c.json") + "' --out '" + (dir / "out") + "'";
  ASSERT_EQ(run_cavern(cmd).code, 0);
  const std::string s1_run = dir / "out/runs/pm_a/pass/seed-1/summary.json";
  const std::string s2_run = dir / "out/runs/pm_b/pass/seed-1/summary.json";
  const std::string before1 = read_text(s1_run), before2 = read_text(s2_run);
  const auto stamp2 = fs::last_write_time(s2_run);
  Json s1 = Json::parse(read_text(dir / "s1.json"));
  s1["planner"]["params"]["velocity_mps"] = {2, 0, 0};
  write_text(dir / "s1.json", s1.dump());
  CliResult r = run_cavern(cmd);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("2 already finished, 2 to run"), std::string::npos) << r.err;
  EXPECT_NE(read_text(s1_run), before1) << "s1 was not rerun with its new speed";
  EXPECT_EQ(read_text(s2_run), before2);
  EXPECT_EQ(fs::last_write_time(s2_run), stamp2) << "s2 was redone";
}

TEST(Campaign, ShardsUnderGnuParallelMergeToTheUnshardedResult) {
  if (std::system("command -v parallel >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "GNU parallel missing";
  TempDir dir;
  write_campaign(dir, basic_variants());
  ASSERT_EQ(
      run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "all") + "' --jobs 1").code,
      0);
  const std::string cmd = "parallel --will-cite -j 2 '" + std::string(CAVERN_BIN) + "' compare '" +
                          (dir / "c.json") + "' --jobs 1 --no-progress --shard {}/2 --out '" +
                          (dir / "shard") + "{}' ::: 1 2 >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  CliResult m = run_cavern("compare --merge '" + (dir / "shard1") + "' '" + (dir / "shard2") +
                           "' --out '" + (dir / "merged") + "'");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(read_text(dir / "merged/comparison.json"), read_text(dir / "all/comparison.json"));
  // Each shard alone is incomplete.
  Json s1 = Json::parse(read_text(dir / "shard1/comparison.json"));
  int missing = 0;
  for (const auto& r : s1["runs"]) missing += r["status"] == "missing";
  EXPECT_EQ(missing, 4);
}

TEST(Campaign, ExpectationsGateCanFail) {
  TempDir dir;
  write_campaign(dir, basic_variants(), {1});
  write_text(dir / "e.json", R"({"rules": [{"variant": "pass", "min_collisions": 1},
                                           {"variant": "none", "min_coverage": 0.9}],
                                 "recorded": {"pm_a/pass": {"mean_speed_mps": 5.0}},
                                 "tolerance": {"mean_speed_mps": 0.1}})");
  CliResult r = run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "o") +
                           "' --check '" + (dir / "e.json") + "'");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("FAIL pm_a/pass: 0 collisions, at least 1 expected"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("FAIL pm_a/pass: mean_speed_mps = "), std::string::npos) << r.out;
  // No ground-truth grid, no coverage: a coverage bound cannot be met by a missing value.
  EXPECT_NE(r.out.find("FAIL pm_a/none seed 1: coverage = null, at least 0.9 expected"),
            std::string::npos)
      << r.out;
  // Recording the measured values makes the speed expectation hold.
  write_text(dir / "e2.json", R"({"rules": [{"variant": "*", "max_collisions": 0}]})");
  ASSERT_EQ(run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "o") + "' --record '" +
                       (dir / "e2.json") + "'")
                .code,
            0);
  CliResult r2 = run_cavern("compare '" + (dir / "c.json") + "' --out '" + (dir / "o") +
                            "' --check '" + (dir / "e2.json") + "'");
  EXPECT_EQ(r2.code, 0) << r2.out;
}

// The comparison tables carry outside_cave_s (seconds flown outside a generated cave's free
// space, null without a cave): per-variant stats over the runs that have it, a CSV column, a
// Markdown column ("-" where no run has it).
TEST(Campaign, ComparisonReportsTimeOutsideTheCave) {
  TempDir dir;
  write_campaign(dir, basic_variants());
  const Campaign c = load_campaign(dir / "c.json");
  double v = 0;
  for (const auto& r : c.runs) {
    Json s{{"collided", false}, {"collisions", 0}, {"sim_time_s", 2.0}};
    s["outside_cave_s"] = r.variant == "pass" ? Json(v += 3) : Json(nullptr);
    const std::string run_dir = dir / ("out/" + r.rel_dir());
    std::filesystem::create_directories(run_dir);
    write_text(run_dir + "/summary.json", s.dump());
  }
  const Report rep = aggregate(c, dir / "out");
  int checked = 0;
  for (const auto& row : rep.json["table"]) {
    if (row["variant"] == "pass") {
      ASSERT_TRUE(row["metrics"].contains("outside_cave_s"));
      EXPECT_GT(row["metrics"]["outside_cave_s"]["mean"].get<double>(), 0);
      ++checked;
    } else {
      EXPECT_FALSE(row["metrics"].contains("outside_cave_s"));
    }
  }
  EXPECT_EQ(checked, 2);  // two scenarios
  EXPECT_NE(rep.csv.find(",outside_cave_s"), std::string::npos);
  EXPECT_NE(rep.markdown.find("| outside cave s |"), std::string::npos);
}

TEST(Campaign, BadCampaignFilesAreBadInput) {
  TempDir dir;
  write_campaign(dir, basic_variants());
  Json c = Json::parse(read_text(dir / "c.json"));
  c["variants"]["broken"] = {{"duration_s", -1}};
  write_text(dir / "bad.json", c.dump());
  CliResult r = run_cavern("compare '" + (dir / "bad.json") + "' --out '" + (dir / "o") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.json: /variants/broken: on "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/duration_s: expected a positive number"), std::string::npos) << r.err;
}

TEST(ClopperPearson, MatchesKnownValues) {
  // Zero events in n trials: 1 - 0.05^(1/n) (the "rule of three" ~ 3/n for large n).
  EXPECT_NEAR(clopper_pearson_upper(0, 20), 1 - std::pow(0.05, 1.0 / 20), 1e-12);
  EXPECT_NEAR(clopper_pearson_upper(0, 300), 3.0 / 300, 2e-4);
  // k = 1, n = 10: the p with P(X <= 1) = 0.05 is 0.3942 (tables of the binomial).
  EXPECT_NEAR(clopper_pearson_upper(1, 10), 0.3942, 1e-4);
  EXPECT_EQ(clopper_pearson_upper(5, 5), 1.0);
}

}  // namespace
}  // namespace cavern::test
