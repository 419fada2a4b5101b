// PNG files (libpng) and MP4 encoding through an ffmpeg child process fed raw RGBA frames.
#ifndef CAVERN_VIEWER_IMAGE_IO_HPP
#define CAVERN_VIEWER_IMAGE_IO_HPP

#include <cstdio>
#include <string>

#include "viewer/render.hpp"

namespace cavern::viewer {

// Writes an RGB PNG (zlib level 1: ~30 ms at 1280x720). Throws RuntimeError.
void write_png(const std::string& path, const Image& img);
// Reads an 8-bit RGB/RGBA PNG (tests). Throws InputError.
Image read_png(const std::string& path);

// True when `name` runs (e.g. "ffmpeg -version"); the result is cached per name.
bool have_program(const std::string& name);

// ffmpeg -f rawvideo -pix_fmt rgba -s WxH -r FPS -i - ... out.mp4 (H.264, yuv420p).
class VideoWriter {
 public:
  VideoWriter(const std::string& path, int width, int height, double fps);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  void add(const Image& img);
  // Waits for ffmpeg; throws RuntimeError if it failed.
  void close();
  long frames() const { return frames_; }

 private:
  std::string path_;
  FILE* pipe_ = nullptr;
  int w_, h_;
  long frames_ = 0;
};

}  // namespace cavern::viewer

#endif
