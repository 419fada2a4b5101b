// The EGL context and the OpenGL 3.3 core drawing code. The only file with GL/EGL headers.
//
// Recipe (FACTS.md §EGL): eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA), a PBUFFER
// config, EGL_OPENGL_API, a 3.3 core context made current with no surface, our own
// framebuffer object, glReadPixels. libOpenGL exports every core entry point: no loader.
#define GL_GLEXT_PROTOTYPES 1
#define EGL_EGLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>

#include "core/errors.hpp"
#include "viewer/render.hpp"

namespace cavern::viewer {
namespace {

const char* kInstall =
    "install the Mesa EGL vendor and software renderer (Debian: apt-get install libegl-mesa0 "
    "libgl1-mesa-dri libegl1 libopengl0)";

std::string egl_err() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", eglGetError());
  return buf;
}

// One EGL display for the process; contexts are counted so the last one terminates it.
std::mutex g_mu;
EGLDisplay g_dpy = EGL_NO_DISPLAY;
int g_users = 0;

EGLDisplay open_display() {
  // 1. Mesa's surfaceless platform: works with no X, no GPU, no environment variables.
  EGLDisplay d = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint maj = 0, min = 0;
  if (d != EGL_NO_DISPLAY && eglInitialize(d, &maj, &min)) return d;
  // 2. A device (a GPU driver without the Mesa platform).
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (query_devices) {
    EGLDeviceEXT devs[8];
    EGLint n = 0;
    if (query_devices(8, devs, &n)) {
      for (EGLint i = 0; i < n; ++i) {
        d = eglGetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devs[i], nullptr);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, &maj, &min)) return d;
      }
    }
  }
  // 3. The default display (EGL_PLATFORM=surfaceless or a running X server).
  d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (d != EGL_NO_DISPLAY && eglInitialize(d, &maj, &min)) return d;
  return EGL_NO_DISPLAY;
}

GLuint compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw RuntimeError(std::string("viewer: shader compile failed: ") + log);
  }
  return s;
}

GLuint program(const char* vs, const char* fs) {
  GLuint p = glCreateProgram();
  GLuint a = compile(GL_VERTEX_SHADER, vs), b = compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, a);
  glAttachShader(p, b);
  glLinkProgram(p);
  glDeleteShader(a);
  glDeleteShader(b);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw RuntimeError(std::string("viewer: shader link failed: ") + log);
  }
  return p;
}

// Flat shading from screen-space derivatives: no normals stored.
const char* kLitFs = R"(#version 330 core
in vec3 wp;
in vec4 vcol;
out vec4 frag;
uniform vec3 eye;
uniform vec3 fwd;
uniform int ortho;
uniform vec3 sun;
uniform float ambient;
uniform float headlight;
uniform vec2 fog;
uniform vec3 bg;
uniform vec3 tint;   // amount, z0, z1
void main() {
  vec3 n = normalize(cross(dFdx(wp), dFdy(wp)));
  vec3 to_eye = ortho == 1 ? -fwd : normalize(eye - wp);
  float l = headlight * abs(dot(n, to_eye)) + (1.0 - headlight) * abs(dot(n, sun));
  float I = ambient + (1.0 - ambient) * l;
  vec3 c = vcol.rgb;
  if (tint.x > 0.0) {
    float h = clamp((wp.z - tint.y) / max(tint.z - tint.y, 1e-6), 0.0, 1.0);
    c *= mix(1.0 - tint.x, 1.0, h);
  }
  c *= I;
  if (fog.y > fog.x) {
    float f = clamp((length(eye - wp) - fog.x) / (fog.y - fog.x), 0.0, 1.0);
    c = mix(c, bg, f);
  }
  frag = vec4(c, vcol.a);
}
)";

const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
uniform mat4 vp;
uniform vec4 colour;
out vec3 wp;
out vec4 vcol;
void main() { wp = pos; vcol = colour; gl_Position = vp * vec4(pos, 1.0); }
)";

const char* kCubeVs = R"(#version 330 core
layout(location = 0) in vec3 corner;
layout(location = 1) in vec4 inst;   // centre, half size
layout(location = 2) in vec4 icol;
uniform mat4 vp;
out vec3 wp;
out vec4 vcol;
void main() {
  wp = inst.xyz + inst.w * corner;
  vcol = icol;
  gl_Position = vp * vec4(wp, 1.0);
}
)";

const char* kFlatVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec4 col;
uniform mat4 vp;
uniform float point_px;
out vec4 vcol;
void main() { vcol = col; gl_PointSize = point_px; gl_Position = vp * vec4(pos, 1.0); }
)";

const char* kFlatFs = R"(#version 330 core
in vec4 vcol;
out vec4 frag;
void main() { frag = vcol; }
)";

struct Chunk {
  float lo[3], hi[3];
  GLsizei first = 0, count = 0;  // in indices
};

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ebo = 0;
  std::vector<Chunk> chunks;
};

struct Plane {
  float a, b, c, d;
};

}  // namespace

struct Renderer::Impl {
  int w = 0, h = 0;
  EGLContext ctx = EGL_NO_CONTEXT;
  GLuint fbo = 0, rb_col = 0, rb_depth = 0;
  GLuint p_mesh = 0, p_cube = 0, p_flat = 0;
  GLuint cube_vao = 0, cube_vbo = 0, inst_vbo = 0;
  GLuint flat_vao = 0, flat_vbo = 0;
  std::vector<GpuMesh> meshes;

  void make_current() {
    if (eglGetCurrentContext() != ctx) eglMakeCurrent(g_dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx);
  }
};

Renderer::Renderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw InputError("--size: expected WxH between 1x1 and 16384x16384");
  Impl& m = *impl_;
  m.w = width;
  m.h = height;
  {
    std::lock_guard<std::mutex> lk(g_mu);
    if (g_users == 0) {
      g_dpy = open_display();
      if (g_dpy == EGL_NO_DISPLAY)
        throw RuntimeError("viewer: cannot open an EGL display (" + egl_err() + "): " + kInstall);
    }
    ++g_users;
  }
  auto fail = [&](const std::string& what) {
    std::lock_guard<std::mutex> lk(g_mu);
    if (--g_users == 0) {
      eglTerminate(g_dpy);
      g_dpy = EGL_NO_DISPLAY;
    }
    throw RuntimeError("viewer: " + what + " (" + egl_err() + "): " + kInstall);
  };
  const EGLint cfg_attr[] = {EGL_SURFACE_TYPE,
                             EGL_PBUFFER_BIT,
                             EGL_RENDERABLE_TYPE,
                             EGL_OPENGL_BIT,
                             EGL_RED_SIZE,
                             8,
                             EGL_GREEN_SIZE,
                             8,
                             EGL_BLUE_SIZE,
                             8,
                             EGL_DEPTH_SIZE,
                             24,
                             EGL_NONE};
  EGLConfig cfg;
  EGLint ncfg = 0;
  if (!eglChooseConfig(g_dpy, cfg_attr, &cfg, 1, &ncfg) || ncfg < 1)
    fail("no EGL config for desktop OpenGL");
  if (!eglBindAPI(EGL_OPENGL_API)) fail("EGL cannot bind the OpenGL API");
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION,
                             3,
                             EGL_CONTEXT_MINOR_VERSION,
                             3,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                             EGL_NONE};
  m.ctx = eglCreateContext(g_dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
  if (m.ctx == EGL_NO_CONTEXT) fail("cannot create an OpenGL 3.3 core context");
  if (!eglMakeCurrent(g_dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, m.ctx)) {
    eglDestroyContext(g_dpy, m.ctx);
    fail("cannot make the context current without a surface (EGL_KHR_surfaceless_context)");
  }

  glGenFramebuffers(1, &m.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  glGenRenderbuffers(1, &m.rb_col);
  glBindRenderbuffer(GL_RENDERBUFFER, m.rb_col);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m.rb_col);
  glGenRenderbuffers(1, &m.rb_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, m.rb_depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m.rb_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RuntimeError("viewer: framebuffer incomplete at " + std::to_string(width) + "x" +
                       std::to_string(height));
  glViewport(0, 0, width, height);

  m.p_mesh = program(kMeshVs, kLitFs);
  m.p_cube = program(kCubeVs, kLitFs);
  m.p_flat = program(kFlatVs, kFlatFs);

  // Unit cube [-1, 1]^3 as 12 triangles.
  static const float c[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  static const int f[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                               {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::vector<float> cv;
  for (const auto& t : f)
    for (int k : t) cv.insert(cv.end(), c[k], c[k] + 3);
  glGenVertexArrays(1, &m.cube_vao);
  glBindVertexArray(m.cube_vao);
  glGenBuffers(1, &m.cube_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.cube_vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(cv.size() * sizeof(float)), cv.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  glGenBuffers(1, &m.inst_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.inst_vbo);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(CubeInstance), nullptr);
  glVertexAttribDivisor(1, 1);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(CubeInstance),
                        reinterpret_cast<void*>(offsetof(CubeInstance, c)));
  glVertexAttribDivisor(2, 1);

  glGenVertexArrays(1, &m.flat_vao);
  glBindVertexArray(m.flat_vao);
  glGenBuffers(1, &m.flat_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.flat_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(CVertex), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(CVertex),
                        reinterpret_cast<void*>(offsetof(CVertex, c)));
  glBindVertexArray(0);
  glEnable(GL_PROGRAM_POINT_SIZE);
}

Renderer::~Renderer() {
  Impl& m = *impl_;
  if (m.ctx == EGL_NO_CONTEXT) return;
  m.make_current();
  for (auto& g : m.meshes) {
    glDeleteVertexArrays(1, &g.vao);
    glDeleteBuffers(1, &g.vbo);
    glDeleteBuffers(1, &g.ebo);
  }
  glDeleteVertexArrays(1, &m.cube_vao);
  glDeleteVertexArrays(1, &m.flat_vao);
  glDeleteBuffers(1, &m.cube_vbo);
  glDeleteBuffers(1, &m.inst_vbo);
  glDeleteBuffers(1, &m.flat_vbo);
  glDeleteProgram(m.p_mesh);
  glDeleteProgram(m.p_cube);
  glDeleteProgram(m.p_flat);
  glDeleteRenderbuffers(1, &m.rb_col);
  glDeleteRenderbuffers(1, &m.rb_depth);
  glDeleteFramebuffers(1, &m.fbo);
  eglMakeCurrent(g_dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(g_dpy, m.ctx);
  std::lock_guard<std::mutex> lk(g_mu);
  if (--g_users == 0) {
    eglTerminate(g_dpy);
    g_dpy = EGL_NO_DISPLAY;
  }
}

int Renderer::width() const { return impl_->w; }
int Renderer::height() const { return impl_->h; }

std::string Renderer::gl_renderer() const {
  impl_->make_current();
  const auto* s = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return s ? s : "";
}

int Renderer::add_mesh(const TriMesh& mesh, double chunk_m) {
  Impl& m = *impl_;
  m.make_current();
  GpuMesh g;
  const size_t nt = mesh.triangles();
  const size_t nv = mesh.vertices.size() / 3;
  // Bounds and a grid of chunks by triangle centroid.
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (size_t v = 0; v < nv; ++v)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], mesh.vertices[3 * v + size_t(a)]);
      hi[a] = std::max(hi[a], mesh.vertices[3 * v + size_t(a)]);
    }
  const double cm = std::max(chunk_m, 0.1);
  int n[3];
  for (int a = 0; a < 3; ++a)
    n[a] = nv ? std::clamp(int(std::ceil((hi[a] - lo[a]) / cm)), 1, 256) : 1;
  std::vector<uint32_t> cell(nt);
  for (size_t t = 0; t < nt; ++t) {
    int ci[3];
    for (int a = 0; a < 3; ++a) {
      float c = 0;
      for (int k = 0; k < 3; ++k)
        c += mesh.vertices[3 * size_t(mesh.indices[3 * t + size_t(k)]) + size_t(a)];
      c /= 3;
      ci[a] = std::clamp(int((c - lo[a]) / float(cm)), 0, n[a] - 1);
    }
    cell[t] = uint32_t(ci[0] + n[0] * (ci[1] + n[1] * ci[2]));
  }
  std::vector<uint32_t> order(nt);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return cell[a] < cell[b]; });
  std::vector<uint32_t> idx;
  idx.reserve(mesh.indices.size());
  for (size_t i = 0; i < nt; ++i) {
    const uint32_t t = order[i];
    if (i == 0 || cell[t] != cell[order[i - 1]]) {
      Chunk c;
      for (int a = 0; a < 3; ++a) c.lo[a] = 1e30f, c.hi[a] = -1e30f;
      c.first = GLsizei(idx.size());
      g.chunks.push_back(c);
    }
    Chunk& c = g.chunks.back();
    for (int k = 0; k < 3; ++k) {
      const uint32_t vi = mesh.indices[3 * size_t(t) + size_t(k)];
      idx.push_back(vi);
      for (int a = 0; a < 3; ++a) {
        const float p = mesh.vertices[3 * size_t(vi) + size_t(a)];
        c.lo[a] = std::min(c.lo[a], p);
        c.hi[a] = std::max(c.hi[a], p);
      }
    }
    c.count += 3;
  }
  glGenVertexArrays(1, &g.vao);
  glBindVertexArray(g.vao);
  glGenBuffers(1, &g.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.vertices.size() * sizeof(float)),
               mesh.vertices.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  glGenBuffers(1, &g.ebo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx.size() * sizeof(uint32_t)), idx.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
  m.meshes.push_back(std::move(g));
  return int(m.meshes.size()) - 1;
}

void Renderer::render(const Camera& cam, Rgba bg, const std::vector<MeshDraw>& meshes,
                      const Overlays& ov, const LightParams& light, Image& out,
                      RenderStats* stats) {
  Impl& m = *impl_;
  m.make_current();
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  glViewport(0, 0, m.w, m.h);
  glClearColor(bg.r / 255.f, bg.g / 255.f, bg.b / 255.f, 1.f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_BLEND);

  const Eigen::Matrix4f vp = cam.proj(double(m.w) / double(m.h)) * cam.view();
  // Frustum planes (Gribb & Hartmann), inside when a*x + b*y + c*z + d >= 0.
  Plane planes[6];
  for (int i = 0; i < 3; ++i) {
    for (int s = 0; s < 2; ++s) {
      const float sg = s ? -1.f : 1.f;
      Plane& p = planes[2 * i + s];
      p.a = vp(3, 0) + sg * vp(i, 0);
      p.b = vp(3, 1) + sg * vp(i, 1);
      p.c = vp(3, 2) + sg * vp(i, 2);
      p.d = vp(3, 3) + sg * vp(i, 3);
    }
  }
  const Eigen::Vector3f eye = cam.eye.cast<float>();
  const Eigen::Vector3f fwd = cam.forward().cast<float>();
  Eigen::Vector3f sun(0.3f, 0.5f, 0.81f);
  sun.normalize();

  auto set_lit_uniforms = [&](GLuint p) {
    glUseProgram(p);
    glUniformMatrix4fv(glGetUniformLocation(p, "vp"), 1, GL_FALSE, vp.data());
    glUniform3f(glGetUniformLocation(p, "eye"), eye.x(), eye.y(), eye.z());
    glUniform3f(glGetUniformLocation(p, "fwd"), fwd.x(), fwd.y(), fwd.z());
    glUniform1i(glGetUniformLocation(p, "ortho"), cam.ortho ? 1 : 0);
    glUniform3f(glGetUniformLocation(p, "sun"), sun.x(), sun.y(), sun.z());
    glUniform1f(glGetUniformLocation(p, "ambient"), float(light.ambient));
    glUniform1f(glGetUniformLocation(p, "headlight"), float(light.headlight));
    glUniform2f(glGetUniformLocation(p, "fog"), float(light.fog_start_m), float(light.fog_end_m));
    glUniform3f(glGetUniformLocation(p, "bg"), bg.r / 255.f, bg.g / 255.f, bg.b / 255.f);
    glUniform3f(glGetUniformLocation(p, "tint"), 0.f, 0.f, 1.f);
  };

  RenderStats st;
  set_lit_uniforms(m.p_mesh);
  for (const MeshDraw& d : meshes) {
    if (d.id < 0 || size_t(d.id) >= m.meshes.size()) continue;
    const GpuMesh& g = m.meshes[size_t(d.id)];
    if (d.cull_back) {
      glEnable(GL_CULL_FACE);
      glCullFace(GL_BACK);
      glFrontFace(GL_CCW);
    } else {
      glDisable(GL_CULL_FACE);
    }
    glUniform4f(glGetUniformLocation(m.p_mesh, "colour"), d.colour.r / 255.f, d.colour.g / 255.f,
                d.colour.b / 255.f, 1.f);
    glUniform3f(glGetUniformLocation(m.p_mesh, "tint"), float(d.height_tint), float(d.tint_z0),
                float(d.tint_z1));
    glBindVertexArray(g.vao);
    st.chunks_total += g.chunks.size();
    GLsizei run_first = 0, run_count = 0;
    auto flush = [&]() {
      if (run_count > 0)
        glDrawElements(GL_TRIANGLES, run_count, GL_UNSIGNED_INT,
                       reinterpret_cast<void*>(size_t(run_first) * sizeof(uint32_t)));
      run_count = 0;
    };
    for (const Chunk& c : g.chunks) {
      bool vis = true;
      for (const Plane& p : planes) {
        const float x = p.a >= 0 ? c.hi[0] : c.lo[0];
        const float y = p.b >= 0 ? c.hi[1] : c.lo[1];
        const float z = p.c >= 0 ? c.hi[2] : c.lo[2];
        if (p.a * x + p.b * y + p.c * z + p.d < 0) {
          vis = false;
          break;
        }
      }
      if (vis && d.max_dist_m > 0) {
        float d2 = 0;
        for (int a = 0; a < 3; ++a) {
          const float e = eye[a];
          const float q = std::clamp(e, c.lo[a], c.hi[a]);
          d2 += (e - q) * (e - q);
        }
        vis = d2 <= float(d.max_dist_m * d.max_dist_m);
      }
      if (!vis) {
        flush();
        continue;
      }
      ++st.chunks_drawn;
      st.triangles_drawn += size_t(c.count / 3);
      if (run_count > 0 && run_first + run_count == c.first) {
        run_count += c.count;
      } else {
        flush();
        run_first = c.first;
        run_count = c.count;
      }
    }
    flush();
  }
  glDisable(GL_CULL_FACE);

  if (ov.on_top) glClear(GL_DEPTH_BUFFER_BIT);
  if (!ov.cubes.empty()) {
    set_lit_uniforms(m.p_cube);
    glBindVertexArray(m.cube_vao);
    glBindBuffer(GL_ARRAY_BUFFER, m.inst_vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(ov.cubes.size() * sizeof(CubeInstance)),
                 ov.cubes.data(), GL_STREAM_DRAW);
    glDrawArraysInstanced(GL_TRIANGLES, 0, 36, GLsizei(ov.cubes.size()));
  }
  glUseProgram(m.p_flat);
  glUniformMatrix4fv(glGetUniformLocation(m.p_flat, "vp"), 1, GL_FALSE, vp.data());
  glUniform1f(glGetUniformLocation(m.p_flat, "point_px"), ov.point_px);
  glBindVertexArray(m.flat_vao);
  glBindBuffer(GL_ARRAY_BUFFER, m.flat_vbo);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  auto draw = [&](const std::vector<CVertex>& v, GLenum mode) {
    if (v.empty()) return;
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(CVertex)), v.data(), GL_STREAM_DRAW);
    glDrawArrays(mode, 0, GLsizei(v.size()));
  };
  draw(ov.triangles, GL_TRIANGLES);
  draw(ov.lines, GL_LINES);
  draw(ov.points, GL_POINTS);
  glDisable(GL_BLEND);
  glBindVertexArray(0);

  out.width = m.w;
  out.height = m.h;
  out.rgba.resize(size_t(m.w) * size_t(m.h) * 4);
  std::vector<uint8_t> tmp(out.rgba.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, m.w, m.h, GL_RGBA, GL_UNSIGNED_BYTE, tmp.data());
  const size_t row = size_t(m.w) * 4;
  for (int y = 0; y < m.h; ++y)
    std::memcpy(&out.rgba[size_t(y) * row], &tmp[size_t(m.h - 1 - y) * row], row);
  for (size_t i = 3; i < out.rgba.size(); i += 4) out.rgba[i] = 255;
  if (stats) *stats = st;
}

}  // namespace cavern::viewer
