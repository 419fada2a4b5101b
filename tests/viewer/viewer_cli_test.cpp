// `cavern render` and `cavern plot` through the command line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_util.hpp"
#include "viewer/image_io.hpp"

namespace cavern::viewer {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::read_text;
using test::run_cavern;
using test::TempDir;
using test::write_text;

// A tiny run folder: a closed box room (ASCII PLY) and a vehicle flying along x for 2 s.
void make_run(const std::string& dir, bool with_extras = true) {
  fs::create_directories(dir);
  const std::string mesh = dir + "/room.ply";
  // A 20 x 10 x 6 m room, normals into the room.
  std::ostringstream p;
  p << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
       "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (int k = 0; k < 8; ++k)
    p << ((k & 1) ? 15 : -5) << ' ' << ((k & 2) ? 5 : -5) << ' ' << ((k & 4) ? 6 : 0) << '\n';
  const int f[12][3] = {{0, 1, 2}, {1, 3, 2}, {4, 6, 5}, {5, 6, 7}, {0, 4, 1}, {1, 4, 5},
                        {2, 3, 6}, {3, 7, 6}, {0, 2, 4}, {2, 6, 4}, {1, 5, 3}, {3, 5, 7}};
  for (const auto& t : f) p << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  write_text(mesh, p.str());
  write_text(dir + "/summary.json",
             R"({"scenario": "tiny", "variant": null, "seed": 1, "collided": false})");
  write_text(
      dir + "/scenario.json",
      json{{"name", "tiny"},
           {"world",
            {{"mesh", mesh},
             {"transform", {{"translation", {0, 0, 0}}, {"rpy_deg", {0, 0, 0}}, {"scale", 1}}}}},
           {"sensors", {{"lidar", {{"rate_hz", 10}}}}}}
          .dump());
  std::ostringstream ts;
  ts << "t,x,y,z,vx,vy,vz,speed,roll,pitch,yaw,vdes_speed,vsafe_speed,h_T,lambda,backup_active,"
        "cloud_dist_m,clearance_m,collided\n";
  for (int i = 0; i <= 100; ++i) {
    const double t = i * 0.02;
    ts << t << ',' << t << ",0,1.5,1,0,0,1,0,0,0,1.2,1," << 1 - t / 4 << ',' << 1 - t / 4 << ",0,"
       << 3 - t << ',' << 3.2 - t << ",0\n";
  }
  write_text(dir + "/timeseries.csv", ts.str());
  if (!with_extras) return;
  fs::create_directories(dir + "/filter");
  std::ostringstream tr;
  tr << "tick,t,k,ts,x,y,z,lo_x,lo_y,lo_z,hi_x,hi_y,hi_z,h\n";
  for (int tick = 0; tick < 2; ++tick)
    for (int k = 0; k < 5; ++k) {
      const double x = tick + 0.2 * k;
      tr << tick * 100 << ',' << tick << ',' << k << ',' << 0.1 * k << ',' << x << ",0,1.5,"
         << x - 0.05 * k << ",-0.1,1.4," << x + 0.05 * k << ",0.1,1.6,0.5\n";
    }
  write_text(dir + "/filter/trajectories.csv", tr.str());
  fs::create_directories(dir + "/scans");
  std::ofstream sc(dir + "/scans/scan_000000.ply", std::ios::binary);
  sc << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n";
  const float pts[9] = {5, 5, 1, 5, -5, 1, 15, 0, 3};
  sc.write(reinterpret_cast<const char*>(pts), sizeof pts);
  write_text(dir + "/planner.jsonl",
             "{\"t\": 0, \"path\": [[0,0,1.5],[5,0,1.5],[10,0,1.5]], \"spline\": "
             "[[0,0,1.5],[5,0.5,1.5],[10,0,1.5]], \"carrot\": [2,0,1.5], \"frontiers\": "
             "[{\"centroid\": [12,0,2], \"size\": 20, \"points\": [[12,0,2],[12,1,2]]}]}\n");
}

int count_pngs(const std::string& dir) {
  int n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".png") ++n;
  return n;
}

TEST(ViewerCli, ChaseFramesFollowSizeAndFps) {
  TempDir tmp;
  const std::string run = tmp / "run";
  make_run(run);
  auto r = run_cavern("render '" + run +
                      "' --view chase --size 160x120 --fps 4 --from 0 --to 1 "
                      "--no-video --out '" +
                      (tmp / "out") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(count_pngs(tmp / "out/chase"), 5);
  Image img = read_png(tmp / "out/chase/frame_000004.png");
  EXPECT_EQ(img.width, 160);
  EXPECT_EQ(img.height, 120);
  // Top view, one frame with --at, one PNG file.
  r = run_cavern("render '" + run + "' --view top --size 96x64 --at 1.5 --out '" +
                 (tmp / "top.png") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  img = read_png(tmp / "top.png");
  EXPECT_EQ(img.width, 96);
  EXPECT_EQ(img.height, 64);
  // Poster into the run folder.
  r = run_cavern("render '" + run + "' --view poster --size 200x120");
  ASSERT_EQ(r.code, 0) << r.err;
  img = read_png(run + "/poster.png");
  EXPECT_EQ(img.width, 200);
}

TEST(ViewerCli, Mp4HasTheExpectedFrameCount) {
  if (!have_program("ffmpeg") || !have_program("ffprobe"))
    GTEST_SKIP() << "ffmpeg/ffprobe not installed (Debian: apt-get install ffmpeg): MP4 path "
                    "not tested";
  TempDir tmp;
  const std::string run = tmp / "run";
  make_run(run);
  const std::string mp4 = tmp / "chase.mp4";
  auto r = run_cavern("render '" + run + "' --size 160x120 --fps 10 --from 0 --to 0.9 --out '" +
                      mp4 + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(mp4));
  const std::string cmd =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=nb_read_frames,width,height -of default=nw=1 '" +
      mp4 + "' > '" + (tmp / "probe.txt") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string probe = read_text(tmp / "probe.txt");
  EXPECT_NE(probe.find("nb_read_frames=10"), std::string::npos) << probe;
  EXPECT_NE(probe.find("width=160"), std::string::npos) << probe;
  EXPECT_NE(probe.find("height=120"), std::string::npos) << probe;
  EXPECT_EQ(count_pngs(tmp.path().string()), 0);  // no temporary PNGs
}

struct Broken {
  const char* name;
  std::function<void(const std::string&)> damage;
  const char* file;  // must appear in the message
};

TEST(ViewerCli, MissingOrCorruptPiecesNameTheFile) {
  const std::vector<Broken> cases = {
      {"no timeseries", [](const std::string& d) { fs::remove(d + "/timeseries.csv"); },
       "timeseries.csv"},
      {"no summary", [](const std::string& d) { fs::remove(d + "/summary.json"); }, "summary.json"},
      {"corrupt summary", [](const std::string& d) { write_text(d + "/summary.json", "{\"a\":"); },
       "summary.json"},
      {"no scenario", [](const std::string& d) { fs::remove(d + "/scenario.json"); },
       "scenario.json"},
      {"bad row",
       [](const std::string& d) {
         std::ofstream(d + "/timeseries.csv", std::ios::app) << "1,2,oops\n";
       },
       "timeseries.csv"},
      {"no x column",
       [](const std::string& d) { write_text(d + "/timeseries.csv", "t,y,z\n0,0,0\n"); },
       "timeseries.csv"},
      {"mesh gone", [](const std::string& d) { fs::remove(d + "/room.ply"); }, "room.ply"},
      {"bad trajectories",
       [](const std::string& d) { write_text(d + "/filter/trajectories.csv", "tick,t\n0,x\n"); },
       "trajectories.csv"},
      {"bad scan",
       [](const std::string& d) { write_text(d + "/scans/scan_000000.ply", "ply\nnope\n"); },
       "scan_000000.ply"},
      {"bad planner",
       [](const std::string& d) { write_text(d + "/planner.jsonl", "{\"t\": \"soon\"}\n"); },
       "planner.jsonl"},
  };
  for (const auto& c : cases) {
    TempDir tmp;
    const std::string run = tmp / "run";
    make_run(run);
    c.damage(run);
    auto r =
        run_cavern("render '" + run + "' --size 32x24 --at 0.5 --out '" + (tmp / "f.png") + "'");
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.file), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
  }
  TempDir tmp;
  auto r = run_cavern("render '" + (tmp / "nothing") + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nothing"), std::string::npos);
  r = run_cavern("plot '" + (tmp / "nothing") + "'");
  EXPECT_EQ(r.code, 2);
  make_run(tmp / "run", false);
  r = run_cavern("render '" + (tmp / "run") + "' --size 0x5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--size"), std::string::npos);
  r = run_cavern("render '" + (tmp / "run") + "' --overlays lidar,bogus");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bogus"), std::string::npos);
}

std::vector<double> csv_column(const std::string& path, const std::string& name) {
  std::istringstream in(read_text(path));
  std::string line;
  std::getline(in, line);
  int idx = -1, i = 0;
  std::istringstream hs(line);
  for (std::string c; std::getline(hs, c, ','); ++i)
    if (c == name) idx = i;
  std::vector<double> out;
  if (idx < 0) return out;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string c;
    for (int k = 0; k <= idx; ++k) std::getline(ls, c, ',');
    out.push_back(c.empty() || c == "nan" ? NAN : std::stod(c));
  }
  return out;
}

void expect_series(const json& s, const std::vector<double>& want, const std::string& what) {
  ASSERT_TRUE(s.is_array()) << what;
  ASSERT_EQ(s.size(), want.size()) << what;
  for (size_t i = 0; i < want.size(); ++i) {
    if (std::isnan(want[i]))
      EXPECT_TRUE(s[i].is_null()) << what << "[" << i << "]";
    else
      EXPECT_NEAR(s[i].get<double>(), want[i], 1e-9 * (1 + std::abs(want[i])))
          << what << "[" << i << "]";
  }
}

TEST(ViewerCli, PlotsOfAShippedRunHoldTheSeries) {
  TempDir tmp;
  const std::string run = tmp / "hover";
  auto r = run_cavern("run '" + test::source_path("scenarios/hover.json") + "' --out '" + run +
                      "' --quiet --set /duration_s=2");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cavern("plot '" + run + "' --dump-data '" + (tmp / "data.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const json d = json::parse(read_text(tmp / "data.json"));
  EXPECT_EQ(d["kind"], "run");
  const std::string ts = run + "/timeseries.csv";
  const auto& figs = d["figures"];
  for (const char* f : {"speed", "barrier", "distance"}) {
    ASSERT_TRUE(figs.contains(f)) << f;
    EXPECT_TRUE(fs::exists(figs[f]["file"].get<std::string>())) << f;
    expect_series(figs[f]["series"]["t"], csv_column(ts, "t"), std::string(f) + ".t");
  }
  expect_series(figs["speed"]["series"]["desired"], csv_column(ts, "vdes_speed"), "desired");
  expect_series(figs["speed"]["series"]["filtered"], csv_column(ts, "vsafe_speed"), "filtered");
  expect_series(figs["speed"]["series"]["actual"], csv_column(ts, "speed"), "actual");
  expect_series(figs["barrier"]["series"]["h_T"], csv_column(ts, "h_T"), "h_T");
  expect_series(figs["barrier"]["series"]["lambda"], csv_column(ts, "lambda"), "lambda");
  expect_series(figs["distance"]["series"]["clearance"], csv_column(ts, "clearance_m"),
                "clearance");
  expect_series(figs["distance"]["series"]["cloud_distance"], csv_column(ts, "cloud_dist_m"),
                "cloud");
  EXPECT_FALSE(figs.contains("coverage"));  // no coverage column in a hover run
  EXPECT_TRUE(fs::exists(run + "/plots/speed.png"));
}

// A run with a map and a ground-truth free grid gets the top-down exploration map, drawn
// from coverage_map.csv; a coverage_map.csv without its columns is an input error.
TEST(ViewerCli, ExplorationMapOfAMappedRunHoldsTheColumns) {
  TempDir tmp;
  const std::string run = tmp / "mapped";
  auto r = run_cavern("run '" + test::source_path("scenarios/wall_dash.json") + "' --out '" + run +
                      "' --quiet --set /duration_s=1.2" +
                      " --set /planner/plugin=constant_velocity_mapped");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cavern("plot '" + run + "' --dump-data '" + (tmp / "data.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const json d = json::parse(read_text(tmp / "data.json"));
  ASSERT_TRUE(d["figures"].contains("exploration"));
  const auto& e = d["figures"]["exploration"];
  EXPECT_TRUE(fs::exists(e["file"].get<std::string>()));
  const std::string cm = run + "/coverage_map.csv";
  for (const char* c : {"x", "y", "free", "known", "t_first"})
    expect_series(e["series"][c], csv_column(cm, c), c);
  const auto tf = csv_column(cm, "t_first");
  EXPECT_GT(std::count_if(tf.begin(), tf.end(), [](double v) { return !std::isnan(v); }), 0);
  write_text(cm, "x,y,free\n1,2,3\n");
  r = run_cavern("plot '" + run + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("coverage_map.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("t_first"), std::string::npos) << r.err;
}

// targets.png and replans.png from a hand-made replan log: the vehicle flies along x at
// 5 m/s while coverage grows by 0.01 a second. Flights: a far cluster of 40 (taken at 0 s,
// 30 m away; kept at 2 s within 3 m, so the same flight) for 4 s; a near cluster of 150
// (taken at 4 s from x = 20, exactly 20 m away) for 3 s; no target for 2 s; a far cluster of 10
// for the last second. Give-ups and resolved rows are not flights and have no cost. The
// ground truth's columns: at x = 30 m not wholly known until 10 s, at x = 40 m from 3 s, and
// one with no free voxel at x = 101 m: the flights to x = 40 m (taken at 4 s) and to x = 100 m
// (none left near) are spent, the first is not.
TEST(ViewerCli, TargetsAndReplansOfAReplanLog) {
  TempDir tmp;
  const std::string run = tmp / "run";
  fs::create_directories(run);
  std::string ts = "t,x,y,z,coverage\n";
  for (int k = 0; k <= 10; ++k)
    ts +=
        std::to_string(k) + "," + std::to_string(5 * k) + ",0,1," + std::to_string(0.01 * k) + "\n";
  write_text(run + "/timeseries.csv", ts);
  write_text(run + "/scenario.json", "{}");
  write_text(run + "/coverage_map.csv",
             "x,y,free,known,t_first,t_all\n30,0,3,3,1,10\n40,0,3,3,1,3\n101,0,0,0,nan,nan\n");
  const json log = json::parse(R"([
      [0, "initial", 30, 0, 1, 40, 5, 2, 100],
      [1, "give_up:no_path", 99, 99, 1, 0, 0, 0, 0],
      [2, "stale:kept", 31, 0, 1, 42, 1, 0, 10],
      [4, "near_end", 40, 0, 1, 150, 1, 0.5, 10],
      [7, "near_end:none", 35, 0, 1, 0, 3, 1, 10],
      [9, "retry", 100, 0, 1, 10, 2, 1, 10],
      [9.5, "resolved", 100, 0, 1, 0, 0, 0, 0]])");
  write_text(run + "/summary.json",
             json{{"scenario", "hand"}, {"planner", {{"replan_log", log}}}}.dump());
  auto r = run_cavern("plot '" + run + "' --dump-data '" + (tmp / "d.json") + "'");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const json d = json::parse(read_text(tmp / "d.json"));
  ASSERT_TRUE(d["figures"].contains("targets"));
  ASSERT_TRUE(d["figures"].contains("replans"));
  EXPECT_TRUE(fs::exists(d["figures"]["targets"]["file"].get<std::string>()));
  const json& s = d["figures"]["targets"]["series"];
  expect_series(s["size_from"], {0, 30, 60, 100, 200}, "size_from");
  expect_series(s["far_time_s"], {1, 4, 0, 0, 0}, "far_time_s");
  expect_series(s["far_coverage"], {0.01, 0.04, 0, 0, 0}, "far_coverage");
  expect_series(s["far_targets"], {1, 1, 0, 0, 0}, "far_targets");
  expect_series(s["near_time_s"], {0, 0, 0, 3, 0}, "near_time_s");
  expect_series(s["near_coverage"], {0, 0, 0, 0.03, 0}, "near_coverage");
  expect_series(s["near_targets"], {0, 0, 0, 1, 0}, "near_targets");
  expect_series(s["no_target_s"], {2}, "no_target_s");
  expect_series(s["far_spent_s"], {1, 0, 0, 0, 0}, "far_spent_s");
  expect_series(s["near_spent_s"], {0, 0, 0, 3, 0}, "near_spent_s");
  const json& c = d["figures"]["replans"]["series"];
  expect_series(c["t"], {0, 2, 4, 7, 9}, "replan t");
  expect_series(c["cpu_ms"], {5, 1, 1, 3, 2}, "cpu_ms");
  expect_series(c["cluster_ms"], {2, 0, 0.5, 1, 1}, "cluster_ms");
  // a log that is not rows names the file and the pointer
  write_text(run + "/summary.json", R"({"planner": {"replan_log": [3]}})");
  r = run_cavern("plot '" + run + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("summary.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/planner/replan_log"), std::string::npos) << r.err;
}

TEST(ViewerCli, ComparisonPlotsOneFigurePerMetricWithEveryVariant) {
  TempDir tmp;
  json runs = json::array();
  for (const char* v : {"passthrough", "paper"})
    for (int seed : {1, 2})
      runs.push_back({{"scenario", "wall_dash"},
                      {"variant", v},
                      {"seed", seed},
                      {"dir", std::string("runs/") + v + "-" + std::to_string(seed)},
                      {"summary",
                       {{"min_clearance_m", std::string(v) == "paper" ? 0.3 + seed : -0.1},
                        {"collided", std::string(v) != "paper"},
                        {"filter_call_us", {{"p99", 10.0 * seed}}}}}});
  write_text(tmp / "comparison.json", json{{"name", "ci"}, {"runs", runs}}.dump());
  auto r = run_cavern("plot '" + tmp.path().string() + "' --dump-data '" + (tmp / "d.json") +
                      "' --out '" + (tmp / "figs") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json d = json::parse(read_text(tmp / "d.json"));
  EXPECT_EQ(d["kind"], "comparison");
  const auto& f = d["figures"];
  ASSERT_TRUE(f.contains("metric_min_clearance_m"));
  ASSERT_TRUE(f.contains("metric_collided"));
  ASSERT_TRUE(f.contains("metric_filter_call_us_p99"));
  const auto& m = f["metric_min_clearance_m"];
  EXPECT_EQ(m["variants"], json({"passthrough", "paper"}));
  EXPECT_EQ(m["values"]["paper"]["wall_dash"], json({1.3, 2.3}));
  EXPECT_EQ(m["values"]["passthrough"]["wall_dash"], json({-0.1, -0.1}));
  EXPECT_EQ(f["metric_collided"]["values"]["passthrough"]["wall_dash"], json({1.0, 1.0}));
  EXPECT_TRUE(fs::exists(tmp / "figs/metric_min_clearance_m.png"));
  // A broken comparison file is named.
  write_text(tmp / "comparison.json", "{\"runs\": 3}");
  r = run_cavern("plot '" + tmp.path().string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("comparison.json"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace cavern::viewer
