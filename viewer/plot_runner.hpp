// `cavern plot`: runs viewer/plot.py (matplotlib) on a run or comparison folder.
#ifndef CAVERN_VIEWER_PLOT_RUNNER_HPP
#define CAVERN_VIEWER_PLOT_RUNNER_HPP

#include <string>

namespace cavern::viewer {

struct PlotOptions {
  std::string dir;  // RUN_DIR or COMPARISON_DIR (holds comparison.json)
  std::string out;  // output folder (default DIR/plots)
  std::string format = "png";
  std::string dump_data;  // write the series handed to matplotlib as JSON
  bool quiet = false;
};

// The plot script: $CAVERN_PLOT_SCRIPT, then <exe>/../share/cavern/plot.py (installed), then
// the source tree's viewer/plot.py. Empty when none exists.
std::string find_plot_script();
// A Python that imports matplotlib: $CAVERN_PYTHON, python3 on PATH, /usr/bin/python3.
// Throws RuntimeError naming what to install when there is none.
std::string find_python();
// Checks the folder (InputError naming the file), then runs the script; returns its exit code.
int run_plot(const PlotOptions& o);

}  // namespace cavern::viewer

#endif
