// Headless OpenGL rendering through EGL (Mesa's surfaceless platform; software rendering on a
// machine with no GPU and no display). No GL or EGL header is included here: they stay in
// gl_renderer.cpp.
#ifndef CAVERN_VIEWER_RENDER_HPP
#define CAVERN_VIEWER_RENDER_HPP

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cavern::viewer {

struct Rgba {
  uint8_t r = 0, g = 0, b = 0, a = 255;
  bool operator==(const Rgba&) const = default;
};

// RGBA8 pixels, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0) {}
  Rgba at(int x, int y) const {
    const uint8_t* p = &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
  void set(int x, int y, Rgba c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    uint8_t* p = &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
    p[0] = c.r, p[1] = c.g, p[2] = c.b, p[3] = c.a;
  }
  // Alpha blend of c over the pixel.
  void blend(int x, int y, Rgba c);
};

// A pinhole (or orthographic) camera in the world frame (ENU, z up).
struct Camera {
  Eigen::Vector3d eye{0, 0, 10};
  Eigen::Vector3d target{0, 0, 0};
  Eigen::Vector3d up{0, 0, 1};
  bool ortho = false;
  double fov_y_deg = 60;     // perspective
  double ortho_half_h = 10;  // orthographic: half the visible height (m)
  double near_m = 0.05, far_m = 500;
  Eigen::Matrix4f view() const;
  Eigen::Matrix4f proj(double aspect) const;
  Eigen::Vector3d forward() const { return (target - eye).normalized(); }
};

// A triangle mesh in the world frame (float x, y, z per vertex; three indices a triangle).
struct TriMesh {
  std::vector<float> vertices;
  std::vector<uint32_t> indices;
  size_t triangles() const { return indices.size() / 3; }
};

// One vertex of an unlit overlay (lines, triangles, points).
struct CVertex {
  float p[3];
  uint8_t c[4];
};

// A solid (lit) axis-aligned cube drawn by instancing.
struct CubeInstance {
  float centre[3];
  float half;
  uint8_t c[4];
};

// Everything drawn on top of the meshes in one frame.
struct Overlays {
  std::vector<CVertex> lines;      // GL_LINES pairs (1 px)
  std::vector<CVertex> triangles;  // unlit, colours per vertex (ribbons, markers)
  std::vector<CVertex> points;     // GL_POINTS
  float point_px = 2.0f;
  std::vector<CubeInstance> cubes;  // lit
  bool on_top = false;              // draw after clearing depth (ignore the meshes' depth)
};

// How one uploaded mesh is drawn this frame.
struct MeshDraw {
  int id = -1;
  Rgba colour{200, 200, 200, 255};
  bool cull_back = false;  // back-face culling (CCW front)
  double max_dist_m = 0;   // > 0: skip chunks whose box is farther than this from the eye
  double height_tint = 0;  // 0..1: tint by height (top views)
  double tint_z0 = 0, tint_z1 = 1;
};

struct RenderStats {
  size_t chunks_drawn = 0, chunks_total = 0, triangles_drawn = 0;
};

struct LightParams {
  double ambient = 0.3;    // intensity = ambient + (1-ambient) * light
  double headlight = 1.0;  // share of the light from the eye (rest from a fixed sun)
  double fog_start_m = 0;  // > fog_start: mix towards the background (0 = no fog)
  double fog_end_m = 0;
};

class Renderer {
 public:
  // Creates the EGL context and a framebuffer of width x height. Throws RuntimeError naming
  // what to install when no context can be made.
  Renderer(int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  // Uploads a mesh cut into grid chunks of about chunk_m (for culling). Returns its id.
  int add_mesh(const TriMesh& mesh, double chunk_m = 8.0);
  // Draws and reads the frame back into out (resized to width x height).
  void render(const Camera& cam, Rgba background, const std::vector<MeshDraw>& meshes,
              const Overlays& overlays, const LightParams& light, Image& out,
              RenderStats* stats = nullptr);
  // The GL renderer string (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
  std::string gl_renderer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cavern::viewer

#endif
