#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/errors.hpp"
#include "world/geometry.hpp"
#include "world/synthetic.hpp"
#include "world/world.hpp"

namespace fs = std::filesystem;
using cavern::InputError;
using cavern::MeshTransform;
using cavern::World;
namespace syn = cavern::synthetic;

namespace {

struct TempDir {
  fs::path dir;
  TempDir() {
    dir = fs::temp_directory_path() /
          ("cavern_world_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  static int& counter() {
    static int c = 0;
    return c;
  }
};

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// Loading must throw InputError whose message starts with the file name; never crash.
std::string load_error(const std::string& path) {
  try {
    World::load(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

syn::Mesh unit_box() { return syn::box({0, 0, 0}, {1, 2, 3}, 2); }

}  // namespace

TEST(WorldLoad, MissingFile) {
  TempDir t;
  const std::string p = t.path("nope.ply");
  const std::string e = load_error(p);
  EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
}

TEST(WorldLoad, EmptyFile) {
  TempDir t;
  const std::string p = t.path("empty.ply");
  write_text(p, "");
  const std::string e = load_error(p);
  EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("empty"), std::string::npos) << e;
}

TEST(WorldLoad, Garbage) {
  TempDir t;
  for (const char* name : {"garbage.ply", "garbage.obj", "garbage.stl", "garbage.xyz123"}) {
    const std::string p = t.path(name);
    std::mt19937 rng(7);
    std::string junk;
    for (int i = 0; i < 4096; ++i) junk.push_back(char(rng() & 0xff));
    write_text(p, junk);
    const std::string e = load_error(p);
    EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << name << ": " << e;
  }
}

TEST(WorldLoad, TruncatedBinaryPly) {
  TempDir t;
  const std::string full = t.path("full.ply");
  syn::write_ply_binary(syn::icosphere({0, 0, 0}, 1, 3), full);
  std::ifstream in(full, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Cut inside the header, inside the vertices and inside the faces.
  const size_t header = bytes.find("end_header\n") + 11;
  for (size_t cut : {size_t(40), header + 100, bytes.size() / 2, bytes.size() - 7}) {
    const std::string p = t.path("cut_" + std::to_string(cut) + ".ply");
    write_text(p, bytes.substr(0, cut));
    const std::string e = load_error(p);
    EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << "cut at " << cut << ": " << e;
  }
}

TEST(WorldLoad, ZeroTriangles) {
  TempDir t;
  const std::string p = t.path("points.ply");
  write_text(p,
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n0 1 0\n");
  const std::string e = load_error(p);
  EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << e;
  const std::string obj = t.path("points.obj");
  write_text(obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const std::string e2 = load_error(obj);
  EXPECT_EQ(e2.rfind(obj + ": ", 0), 0u) << e2;
}

TEST(WorldLoad, AllTrianglesDegenerate) {
  TempDir t;
  const std::string p = t.path("flat.ply");
  write_text(p,
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n3 0 0 1\n");
  const std::string e = load_error(p);
  EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("degenerate"), std::string::npos) << e;
}

TEST(WorldLoad, DirectoryIsAnError) {
  TempDir t;
  const std::string e = load_error(t.dir.string());
  EXPECT_FALSE(e.empty());
}

TEST(WorldLoad, PlyObjStlGiveTheSameWorld) {
  TempDir t;
  const syn::Mesh m = unit_box();
  syn::write_ply_binary(m, t.path("b.ply"));
  syn::write_ply_ascii(m, t.path("a.ply"));
  syn::write_obj(m, t.path("b.obj"));
  syn::write_stl_ascii(m, t.path("b.stl"));
  for (const char* name : {"b.ply", "a.ply", "b.obj", "b.stl"}) {
    auto w = World::load(t.path(name));
    EXPECT_EQ(w->triangle_count(), m.triangles()) << name;
    EXPECT_NEAR(w->bounds().min().norm(), 0, 1e-6) << name;
    EXPECT_NEAR((w->bounds().max() - Eigen::Vector3d(1, 2, 3)).norm(), 0, 1e-6) << name;
    EXPECT_NEAR(w->distance({0.5, 1, 1.5}), 0.5, 1e-6) << name;
    cavern::RayHit h;
    ASSERT_TRUE(w->raycast({0.5, 1, 1.5}, {0, 0, 1}, 10, &h)) << name;
    EXPECT_NEAR(h.range, 1.5, 1e-6) << name;
  }
}

TEST(WorldLoad, QuadFacesAreTriangulated) {
  TempDir t;
  const std::string p = t.path("quad.ply");
  write_text(p,
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  auto w = World::load(p);
  EXPECT_EQ(w->triangle_count(), 2u);
}

TEST(WorldLoad, TransformIsApplied) {
  TempDir t;
  const std::string p = t.path("box.ply");
  syn::write_ply_binary(unit_box(), p);
  MeshTransform tf;
  tf.translation = {10, 0, 0};
  tf.rpy_deg = {0, 0, 90};
  tf.scale = 2;
  auto w = World::load(p, tf);
  // x in [0, 2] y in [0, 4] z in [0, 6], rotated 90 deg about z: x' = -y, y' = x; then +10.
  EXPECT_NEAR((w->bounds().min() - Eigen::Vector3d(6, 0, 0)).norm(), 0, 1e-6);
  EXPECT_NEAR((w->bounds().max() - Eigen::Vector3d(10, 2, 6)).norm(), 0, 1e-6);
  MeshTransform bad;
  bad.scale = 0;
  EXPECT_THROW(World::load(p, bad), InputError);
}

TEST(WorldLoad, CacheSharesWorlds) {
  TempDir t;
  const std::string p = t.path("box.ply");
  syn::write_ply_binary(unit_box(), p);
  World::clear_cache();
  auto a = World::load(p);
  auto b = World::load(t.dir.string() + "/./box.ply");
  EXPECT_EQ(a.get(), b.get());
  MeshTransform tf;
  tf.scale = 2;
  auto c = World::load(p, tf);
  EXPECT_NE(a.get(), c.get());
  EXPECT_EQ(World::cache_size(), 2u);
}

TEST(WorldLoad, FromTrianglesDropsDegenerates) {
  syn::Mesh m = unit_box();
  const int32_t n = int32_t(m.vertices.size() / 3);
  m.indices.insert(m.indices.end(), {0, 0, 1});  // zero area
  (void)n;
  auto w = World::from_triangles(m.vertices, m.indices, "mem");
  EXPECT_EQ(w->triangle_count(), unit_box().triangles());
  EXPECT_EQ(w->stats().dropped_degenerate, 1u);
  EXPECT_THROW(World::from_triangles({0, 0, 0}, {0, 0, 5}, "mem"), InputError);
}

TEST(WorldQueries, DistanceAndCollideMatchBruteForce) {
  const syn::Mesh m = syn::noisy_tube(20000, 60, 1.5, 3);
  auto w = World::from_triangles(m.vertices, m.indices);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto b = w->bounds();
  std::vector<int32_t> near;
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p[a] = b.center()[a] + 0.6 * u(rng) * b.sizes()[a];
    double best = 1e300;
    for (size_t k = 0; k < w->triangle_count(); ++k) {
      const auto t = w->triangle(k);
      best = std::min(best, cavern::geom::point_triangle_distance(p, t[0], t[1], t[2]));
    }
    EXPECT_NEAR(w->distance(p), best, 1e-9);
    EXPECT_EQ(w->sphere_collides(p, best * 1.0001 + 1e-9), true);
    EXPECT_EQ(w->sphere_collides(p, best * 0.9999), false);
    const double r = best + 0.3;
    w->triangles_within(p, r, near);
    size_t expect = 0;
    for (size_t k = 0; k < w->triangle_count(); ++k) {
      const auto t = w->triangle(k);
      expect += cavern::geom::point_triangle_distance(p, t[0], t[1], t[2]) <= r;
    }
    EXPECT_NEAR(double(near.size()), double(expect), 0.0) << "r " << r;
  }
}

TEST(WorldQueries, RayMethodsAgree) {
  const syn::Mesh m = syn::noisy_tube(50000, 80, 1.5, 9);
  auto w = World::from_triangles(m.vertices, m.indices);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d o = syn::noisy_tube_centre(80, 0.3);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    cavern::RayHit a, b, c;
    const bool ha = w->raycast_with(cavern::RayMethod::Fast, o, d, 100, &a);
    const bool hb = w->raycast_with(cavern::RayMethod::PerformRaycast, o, d, 100, &b);
    const bool hc = w->raycast_with(cavern::RayMethod::CollisionWorld, o, d, 100, &c);
    ASSERT_EQ(ha, hb);
    ASSERT_EQ(ha, hc);
    if (!ha) continue;
    ++hits;
    EXPECT_NEAR(a.range, b.range, 1e-9);
    EXPECT_NEAR(a.range, c.range, 1e-9);
    EXPECT_NEAR(std::abs(a.normal.dot(c.normal)), 1.0, 1e-9);
  }
  EXPECT_GT(hits, 2900);
}
