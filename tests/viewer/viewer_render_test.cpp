// The renderer and the run-folder readers, without the command line.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/errors.hpp"
#include "test_util.hpp"
#include "viewer/assets.hpp"
#include "viewer/font.hpp"
#include "viewer/image_io.hpp"
#include "viewer/render.hpp"
#include "viewer/render_run.hpp"
#include "viewer/run_data.hpp"
#include "viewer/scene.hpp"

namespace cavern::viewer {
namespace {

using test::TempDir;

// An axis-aligned box with outward CCW triangles.
TriMesh box_mesh(const V3& c, const V3& h) {
  TriMesh m;
  for (int k = 0; k < 8; ++k) {
    m.vertices.push_back(float(c.x() + ((k & 1) ? h.x() : -h.x())));
    m.vertices.push_back(float(c.y() + ((k & 2) ? h.y() : -h.y())));
    m.vertices.push_back(float(c.z() + ((k & 4) ? h.z() : -h.z())));
  }
  const uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.indices.insert(m.indices.end(), t, t + 3);
  return m;
}

bool near(Rgba a, Rgba b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

std::string str(Rgba c) {
  return "(" + std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b) + ")";
}

TEST(ViewerRender, BoxAtKnownPoseFromKnownCamera) {
  Renderer r(160, 120);
  EXPECT_FALSE(r.gl_renderer().empty());
  const TriMesh box = box_mesh(V3(5, 0, 1), V3(0.5, 0.5, 0.5));
  EXPECT_GT(signed_volume(box), 0.9);
  const int id = r.add_mesh(box, 8.0);
  Camera cam;
  cam.eye = V3(0, 0, 1);
  cam.target = V3(5, 0, 1);
  cam.fov_y_deg = 60;
  const Rgba bg{10, 20, 30, 255}, red{200, 40, 40, 255};
  MeshDraw d;
  d.id = id;
  d.colour = red;
  d.cull_back = true;
  LightParams light;  // headlight only: a face seen head-on has exactly its colour
  light.headlight = 1.0;
  Image img;
  RenderStats st;
  r.render(cam, bg, {d}, Overlays{}, light, img, &st);
  ASSERT_EQ(img.width, 160);
  ASSERT_EQ(img.height, 120);
  EXPECT_TRUE(near(img.at(80, 60), red, 3)) << str(img.at(80, 60));
  EXPECT_TRUE(near(img.at(0, 0), bg, 0)) << str(img.at(0, 0));
  EXPECT_TRUE(near(img.at(159, 119), bg, 0)) << str(img.at(159, 119));
  EXPECT_EQ(st.triangles_drawn, 12u);
  // The front face (x = 4.5) spans tan(angle) = 0.5/4.5 of tan(30 deg): +-11.5 px of 60.
  EXPECT_TRUE(near(img.at(80, 60 - 9), red, 3)) << str(img.at(80, 60 - 9));
  EXPECT_TRUE(near(img.at(80, 60 - 14), bg, 0)) << str(img.at(80, 60 - 14));
  EXPECT_TRUE(near(img.at(80 + 9, 60), red, 3)) << str(img.at(80 + 9, 60));
  EXPECT_TRUE(near(img.at(80 + 14, 60), bg, 0)) << str(img.at(80 + 14, 60));

  // Behind the camera: culled, nothing drawn.
  cam.target = V3(-5, 0, 1);
  r.render(cam, bg, {d}, Overlays{}, light, img, &st);
  EXPECT_TRUE(near(img.at(80, 60), bg, 0));
  EXPECT_EQ(st.triangles_drawn, 0u);
}

TEST(ViewerRender, TopDownOrthoAndOverlays) {
  Renderer r(120, 120);
  Camera cam;
  cam.ortho = true;
  cam.eye = V3(0, 0, 20);
  cam.target = V3(0, 0, 0);
  cam.up = V3(0, 1, 0);
  cam.ortho_half_h = 10;
  Overlays ov;
  // A green cube at (5, 5): right half and upper half of the image.
  ov.cubes.push_back({{5, 5, 0}, 1.0f, {20, 220, 40, 255}});
  // A blue unlit triangle pair at (-5, -5).
  add_ribbon(ov, {V3(-7, -5, 0), V3(-3, -5, 0)}, {Rgba{30, 40, 250, 255}}, 2.0, cam);
  LightParams light;
  light.headlight = 1.0;
  Image img;
  r.render(cam, {0, 0, 0, 255}, {}, ov, light, img);
  // x = 5 -> column 60 + 5 * 6 = 90; y = 5 -> row 60 - 30 = 30.
  EXPECT_TRUE(near(img.at(90, 30), {20, 220, 40, 255}, 3)) << str(img.at(90, 30));
  EXPECT_TRUE(near(img.at(30, 90), {30, 40, 250, 255}, 1)) << str(img.at(30, 90));
  EXPECT_TRUE(near(img.at(60, 60), {0, 0, 0, 255}, 0));
}

TEST(ViewerRender, FontDrawsPixels) {
  Image img(40, 12);
  draw_text(img, 1, 1, "H0", {255, 255, 255, 255}, 1, false);
  int lit = 0;
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 40; ++x) lit += img.at(x, y).r > 0;
  EXPECT_GT(lit, 20);
  EXPECT_EQ(text_width("abc", 2), 36);
}

TEST(ViewerRender, PngRoundTrip) {
  TempDir tmp;
  Image img(7, 5);
  img.set(3, 2, {1, 2, 3, 255});
  write_png(tmp / "a.png", img);
  Image back = read_png(tmp / "a.png");
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.at(3, 2), (Rgba{1, 2, 3, 255}));
}

TEST(ViewerOptions, OverlaysAndFrameCount) {
  const unsigned d = default_overlays("chase");
  EXPECT_EQ(parse_overlays("", d), d);
  EXPECT_EQ(parse_overlays("none", d), 0u);
  EXPECT_EQ(parse_overlays("hud,vehicle", d), unsigned(kHud | kVehicle));
  EXPECT_EQ(parse_overlays("-hud", d), d & ~unsigned(kHud));
  EXPECT_EQ(parse_overlays("+map", d), d | unsigned(kMap));
  EXPECT_THROW(parse_overlays("bogus", d), InputError);
  EXPECT_EQ(frame_count(0, 1, 4), 5);
  EXPECT_EQ(frame_count(0, 0.9, 10), 10);
  EXPECT_EQ(frame_count(2, 2, 30), 1);
}

TEST(ViewerData, PlyPointsFloatDoubleAscii) {
  TempDir tmp;
  {
    std::ofstream f(tmp / "f.ply", std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\ncomment t 1.5\nelement vertex 2\n"
         "property float x\nproperty float y\nproperty float z\nproperty uchar intensity\n"
         "end_header\n";
    const float p[2][3] = {{1, 2, 3}, {4, 5, 6}};
    for (const auto& q : p) {
      f.write(reinterpret_cast<const char*>(q), 12);
      f.put(7);
    }
  }
  auto a = read_ply_points(tmp / "f.ply");
  ASSERT_EQ(a.size(), 6u);
  EXPECT_FLOAT_EQ(a[4], 5);
  {
    std::ofstream f(tmp / "d.ply", std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
         "property double x\nproperty double y\nproperty double z\nend_header\n";
    const double p[3] = {-1.5, 2.25, 9};
    f.write(reinterpret_cast<const char*>(p), 24);
  }
  auto b = read_ply_points(tmp / "d.ply");
  ASSERT_EQ(b.size(), 3u);
  EXPECT_FLOAT_EQ(b[1], 2.25f);
  test::write_text(tmp / "a.ply",
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float "
                   "y\nproperty float z\nend_header\n1 2 3\n");
  EXPECT_EQ(read_ply_points(tmp / "a.ply").size(), 3u);
  // Truncated: named in the error.
  test::write_text(tmp / "t.ply",
                   "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float "
                   "x\nproperty float y\nproperty float z\nend_header\nxx");
  try {
    read_ply_points(tmp / "t.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.ply"), std::string::npos);
  }
}

TEST(ViewerData, PlannerJsonlAndCsv) {
  TempDir tmp;
  test::write_text(tmp / "planner.jsonl",
                   "{\"t\": 0, \"path\": [[0,0,1],[1,0,1]], \"carrot\": [1,0,1]}\n"
                   "{\"t\": 2, \"frontiers\": [{\"points\": [[2,2,1],[4,2,1]]}]}\n");
  auto s = read_planner_jsonl(tmp / "planner.jsonl");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].path.size(), 2u);  // kept from the previous line
  ASSERT_EQ(s[1].frontiers.size(), 1u);
  EXPECT_DOUBLE_EQ(s[1].frontiers[0].centroid[0], 3);
  test::write_text(tmp / "bad.jsonl", "{\"t\": 0, \"path\": [[0,0]]}\n");
  EXPECT_THROW(read_planner_jsonl(tmp / "bad.jsonl"), InputError);
  test::write_text(tmp / "planner.csv",
                   "t,kind,id,x,y,z\n0,path,0,0,0,1\n0,path,1,1,0,1\n0,carrot,0,1,0,1\n"
                   "0,frontier,3,2,2,1\n1,spline,0,0,0,1\n");
  auto c = read_planner_csv(tmp / "planner.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].path.size(), 2u);
  EXPECT_TRUE(c[0].carrot.has_value());
  EXPECT_EQ(c[0].frontiers.size(), 1u);
}

TEST(ViewerData, CachedCaveLookup) {
  TempDir tmp;
  test::write_text(tmp / "paper-3.ply", "x");
  test::write_text(tmp / "paper-31.ply", "x");
  setenv("CAVERN_CACHE_DIR", tmp.path().c_str(), 1);
  EXPECT_EQ(find_cached_cave("paper", 3), tmp / "paper-3.ply");
  EXPECT_EQ(find_cached_cave("paper", 4), "");
  unsetenv("CAVERN_CACHE_DIR");
}

}  // namespace
}  // namespace cavern::viewer
