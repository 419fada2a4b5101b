// `cavern render`: frames, MP4 and the poster of one run folder.
#ifndef CAVERN_VIEWER_RENDER_RUN_HPP
#define CAVERN_VIEWER_RENDER_RUN_HPP

#include <optional>
#include <string>
#include <vector>

namespace cavern::viewer {

// Overlay bits. Defaults per view: see default_overlays().
enum Overlay : unsigned {
  kMesh = 1u << 0,        // the world mesh
  kGrid = 1u << 1,        // ground grid at z = 0 (default only when the run has no world)
  kVehicle = 1u << 2,     // the quadrotor at its pose
  kTrail = 1u << 3,       // the path flown so far, coloured by speed
  kLidar = 1u << 4,       // the latest saved scan
  kBackup = 1u << 5,      // the backup trajectory, yellow (now) to blue (end of horizon)
  kBoxes = 1u << 6,       // the robust boxes around it
  kPath = 1u << 7,        // planner path (A*)
  kSpline = 1u << 8,      // planner spline
  kCarrot = 1u << 9,      // planner carrot
  kFrontiers = 1u << 10,  // frontier clusters
  kMap = 1u << 11,        // occupied OctoMap leaves (map.bt)
  kFree = 1u << 12,       // free OctoMap leaves as points
  kHud = 1u << 13,        // time, speed, h_T, lambda
};
unsigned default_overlays(const std::string& view);
// "all", "none", "default", a comma list of names (replaces the defaults) or +name/-name
// (modifies them). Throws InputError naming the unknown overlay.
unsigned parse_overlays(const std::string& spec, unsigned defaults);
std::string overlay_names();

struct RenderOptions {
  std::vector<std::string> views{"chase"};  // chase | top | poster
  int width = 1280, height = 720;
  double fps = 30;
  std::optional<double> from, to;
  std::string overlays;       // empty = the view's defaults
  std::string out;            // DIR (default RUN_DIR/render), FILE.mp4 or FILE.png
  std::string mesh;           // overrides the scenario's mesh
  std::string cull = "auto";  // auto | on | off
  bool frames = true;         // PNG frames (into a folder)
  bool video = true;          // MP4 (when ffmpeg is installed)
  double draw_distance_m = 60;
  double chase_distance_m = 4, chase_height_m = 1.5;
  bool quiet = false;
};

struct RenderReport {
  std::vector<std::string> files;  // written
  long frames = 0;
  double render_ms_per_frame = 0;  // GL draw + read back (last view)
  double total_ms_per_frame = 0;   // including overlays, PNG and video encoding
  double triangles_per_frame = 0;
};

// Number of frames for [from, to] at fps: floor((to - from) * fps) + 1.
long frame_count(double from, double to, double fps);

RenderReport render_run(const std::string& run_dir, const RenderOptions& opt);

}  // namespace cavern::viewer

#endif
