// `cavern render` and `cavern plot`.
#include "app/commands.hpp"

#include <cstdio>
#include <sstream>

#include "core/errors.hpp"
#include "viewer/plot_runner.hpp"
#include "viewer/render_run.hpp"

namespace cavern::viewer {
namespace {

class RenderCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand(
        "render",
        "render a run folder headless (EGL, no display): PNG frames, MP4 (with ffmpeg), poster");
    sub_->add_option("run_dir", dir_, "run folder written by cavern run")->required();
    sub_->add_option("--view", views_,
                     "chase (behind the vehicle), top (whole cave from above, like the paper's "
                     "Fig. 6) or poster (RUN_DIR/poster.png); comma list or repeated")
        ->delimiter(',');
    sub_->add_option("--size", size_, "image size WxH")->default_str("1280x720");
    sub_->add_option("--fps", o_.fps, "frames per second of simulated time")->default_val(30);
    sub_->add_option("--from", from_, "first frame time (s; default the run's start)");
    sub_->add_option("--to", to_, "last frame time (s; default the run's end)");
    sub_->add_option("--at", at_, "one frame at this time (same as --from T --to T)");
    sub_->add_option("--overlays", o_.overlays,
                     "overlays: all, none, default, planner, or a comma list of " +
                         overlay_names() + "; +name/-name adds to/removes from the defaults");
    sub_->add_option("--out", o_.out,
                     "output: DIR (DIR/<view>/frame_NNNNNN.png and DIR/<view>.mp4; default "
                     "RUN_DIR/render), FILE.mp4, or FILE.png (one frame or the poster)");
    sub_->add_option("--mesh", o_.mesh, "world mesh to draw instead of the scenario's");
    sub_->add_option("--cull", o_.cull, "back-face culling: auto (on for a closed mesh), on, off")
        ->default_val("auto");
    sub_->add_option("--draw-distance", o_.draw_distance_m,
                     "chase view: mesh chunks farther than this are not drawn (m)")
        ->default_val(60);
    sub_->add_flag("--no-frames", no_frames_, "no PNG frames (MP4 only)");
    sub_->add_flag("--no-video", no_video_, "no MP4 (PNG frames only)");
    sub_->add_flag("--quiet", o_.quiet, "no summary lines");
  }
  int run() override {
    if (!views_.empty()) o_.views = views_;
    int w = 0, h = 0;
    char x = 0;
    std::istringstream ss(size_);
    if (!(ss >> w >> x >> h) || (x != 'x' && x != 'X') || !ss.eof() || w < 1 || h < 1 ||
        w > 16384 || h > 16384)
      throw InputError("--size: expected WxH (e.g. 1280x720), got '" + size_ + "'");
    o_.width = w;
    o_.height = h;
    if (at_) from_ = to_ = at_;
    o_.from = from_;
    o_.to = to_;
    o_.frames = !no_frames_;
    o_.video = !no_video_;
    render_run(dir_, o_);
    return 0;
  }

 private:
  RenderOptions o_;
  std::string dir_, size_ = "1280x720";
  std::vector<std::string> views_;
  std::optional<double> from_, to_, at_;
  bool no_frames_ = false, no_video_ = false;
};

class PlotCommand : public Command {
 public:
  void add_to(CLI::App& app) override {
    sub_ = app.add_subcommand(
        "plot",
        "plot a run folder (speeds, h_T and lambda, distances, coverage) or a "
        "comparison folder (one figure per metric, variants side by side) with matplotlib");
    sub_->add_option("dir", o_.dir, "RUN_DIR or COMPARISON_DIR (with comparison.json)")->required();
    sub_->add_option("--out", o_.out, "folder for the figures (default DIR/plots)");
    sub_->add_option("--format", o_.format, "png, pdf or svg")->default_val("png");
    sub_->add_option("--dump-data", o_.dump_data,
                     "also write the series handed to matplotlib to this JSON file");
    sub_->add_flag("--quiet", o_.quiet, "no list of written files");
  }
  int run() override { return run_plot(o_); }

 private:
  PlotOptions o_;
};

}  // namespace

void register_commands(std::vector<std::unique_ptr<Command>>& cmds) {
  cmds.push_back(std::make_unique<RenderCommand>());
  cmds.push_back(std::make_unique<PlotCommand>());
}

}  // namespace cavern::viewer
