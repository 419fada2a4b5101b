#include "viewer/image_io.hpp"

#include <png.h>
#include <sys/wait.h>

#include <csignal>
#include <cstdlib>
#include <map>
#include <mutex>
#include <vector>

#include "core/errors.hpp"

namespace cavern::viewer {

namespace {
std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'')
      o += "'\\''";
    else
      o += c;
  }
  return o + "'";
}
}  // namespace

void write_png(const std::string& path, const Image& img) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw RuntimeError(path + ": cannot open for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    std::fclose(f);
    throw RuntimeError(path + ": libpng init failed");
  }
  std::vector<uint8_t> row(size_t(img.width) * 3);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    throw RuntimeError(path + ": PNG write failed");
  }
  png_init_io(png, f);
  png_set_compression_level(png, 1);
  png_set_filter(png, 0, PNG_FILTER_SUB);
  png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) {
    const uint8_t* s = &img.rgba[size_t(y) * size_t(img.width) * 4];
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) row[size_t(x) * 3 + size_t(c)] = s[size_t(x) * 4 + size_t(c)];
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(f) != 0) throw RuntimeError(path + ": write failed");
}

Image read_png(const std::string& path) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&im, path.c_str()))
    throw InputError(path + ": not a readable PNG");
  im.format = PNG_FORMAT_RGBA;
  Image out(int(im.width), int(im.height));
  if (!png_image_finish_read(&im, nullptr, out.rgba.data(), 0, nullptr)) {
    png_image_free(&im);
    throw InputError(path + ": PNG decode failed");
  }
  return out;
}

bool have_program(const std::string& name) {
  static std::mutex mu;
  static std::map<std::string, bool> cache;
  std::lock_guard<std::mutex> lk(mu);
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  const std::string cmd = shell_quote(name) + " -version >/dev/null 2>&1 </dev/null";
  const int rc = std::system(cmd.c_str());
  const bool ok = rc != -1 && WIFEXITED(rc) && WEXITSTATUS(rc) == 0;
  cache[name] = ok;
  return ok;
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), w_(width), h_(height) {
  if (!have_program("ffmpeg"))
    throw RuntimeError("ffmpeg not found: install it (Debian: apt-get install ffmpeg)");
  char rate[64];
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  // yuv420p needs even sizes: pad by one pixel when odd.
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgba -s " +
                          std::to_string(width) + "x" + std::to_string(height) + " -r " + rate +
                          " -i - -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -preset "
                          "veryfast -crf 20 -pix_fmt yuv420p -movflags +faststart " +
                          shell_quote(path);
  std::signal(SIGPIPE, SIG_IGN);
  pipe_ = popen(cmd.c_str(), "w");
  if (!pipe_) throw RuntimeError(path + ": cannot start ffmpeg");
}

VideoWriter::~VideoWriter() {
  if (pipe_) pclose(pipe_);
}

void VideoWriter::add(const Image& img) {
  if (!pipe_) throw RuntimeError(path_ + ": video already closed");
  if (img.width != w_ || img.height != h_)
    throw RuntimeError(path_ + ": frame size differs from the video size");
  if (std::fwrite(img.rgba.data(), 1, img.rgba.size(), pipe_) != img.rgba.size())
    throw RuntimeError(path_ + ": ffmpeg stopped accepting frames (see its message above)");
  ++frames_;
}

void VideoWriter::close() {
  if (!pipe_) return;
  const int rc = pclose(pipe_);
  pipe_ = nullptr;
  if (rc == -1 || !WIFEXITED(rc) || WEXITSTATUS(rc) != 0)
    throw RuntimeError(path_ + ": ffmpeg failed (exit " +
                       std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1) + ")");
}

}  // namespace cavern::viewer
