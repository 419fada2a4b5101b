#include "viewer/plot_runner.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "core/errors.hpp"
#include "core/json_io.hpp"
#include "viewer/run_data.hpp"

namespace cavern::viewer {
namespace fs = std::filesystem;

namespace {
std::string q(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}
int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  if (rc == -1 || !WIFEXITED(rc)) return 128;
  return WEXITSTATUS(rc);
}
}  // namespace

std::string find_plot_script() {
  std::error_code ec;
  if (const char* e = std::getenv("CAVERN_PLOT_SCRIPT"); e && *e && fs::exists(e, ec)) return e;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path inst =
        exe.parent_path().parent_path() / CAVERN_INSTALL_DATADIR / "cavern" / "plot.py";
    if (fs::exists(inst, ec)) return inst.string();
  }
  const fs::path src = fs::path(CAVERN_VIEWER_SOURCE_DIR) / "plot.py";
  if (fs::exists(src, ec)) return src.string();
  return "";
}

std::string find_python() {
  std::vector<std::string> cands;
  if (const char* e = std::getenv("CAVERN_PYTHON"); e && *e) cands.emplace_back(e);
  cands.emplace_back("python3");
  cands.emplace_back("/usr/bin/python3");
  for (const auto& c : cands)
    if (sh(q(c) + " -c 'import matplotlib, numpy' >/dev/null 2>&1 </dev/null") == 0) return c;
  throw RuntimeError(
      "plot: no python3 with matplotlib and numpy found (tried $CAVERN_PYTHON, python3, "
      "/usr/bin/python3): install python3-matplotlib python3-numpy (Debian)");
}

int run_plot(const PlotOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec))
    throw InputError(o.dir + ": expected a run folder or a comparison folder");
  const fs::path d(o.dir);
  if (fs::exists(d / "comparison.json", ec)) {
    const Json j = read_json_file((d / "comparison.json").string());
    if (!j.is_object() || !j.contains("runs") || !j["runs"].is_array())
      throw InputError((d / "comparison.json").string() +
                       ": /runs: expected an array of {scenario, variant, seed, summary, dir}");
  } else {
    // The same checks as the renderer: a clear error naming the file before Python starts.
    (void)RunData::load(o.dir);
  }
  if (o.format != "png" && o.format != "pdf" && o.format != "svg")
    throw InputError("--format: expected png, pdf or svg");
  const std::string script = find_plot_script();
  if (script.empty()) throw RuntimeError("plot: viewer/plot.py not found (set CAVERN_PLOT_SCRIPT)");
  const std::string py = find_python();
  std::string cmd =
      "MPLBACKEND=Agg " + q(py) + " " + q(script) + " " + q(o.dir) + " --format " + q(o.format);
  if (!o.out.empty()) cmd += " --out " + q(o.out);
  if (!o.dump_data.empty()) cmd += " --dump-data " + q(o.dump_data);
  if (o.quiet) cmd += " --quiet";
  cmd += " </dev/null";
  return sh(cmd);
}

}  // namespace cavern::viewer
