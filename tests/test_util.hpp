// Helpers shared by the test suites: temporary folders and running the `cavern` command.
#ifndef CAVERN_TESTS_TEST_UTIL_HPP
#define CAVERN_TESTS_TEST_UTIL_HPP

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cavern::test {

namespace fs = std::filesystem;

// A fresh folder under the system temp dir, removed with its contents at scope end.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "cavern-test-XXXXXX").string();
    char* p = mkdtemp(tmpl.data());
    if (!p) throw std::runtime_error("mkdtemp failed");
    path_ = p;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct CliResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs `cavern ARGS` (args are passed to the shell as written) and captures both streams.
inline CliResult run_cavern(const std::string& args, const std::string& env = "") {
  TempDir tmp;
  std::string cmd = env + (env.empty() ? "" : " ") + "'" + std::string(CAVERN_BIN) + "' " + args +
                    " >'" + (tmp / "out") + "' 2>'" + (tmp / "err") + "' </dev/null";
  int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(tmp / "out");
  r.err = read_text(tmp / "err");
  return r;
}

inline std::string source_path(const std::string& rel) {
  return (fs::path(CAVERN_SOURCE_DIR) / rel).string();
}

}  // namespace cavern::test

#endif
