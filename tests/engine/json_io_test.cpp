#include "core/json_io.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>
#include <vector>

#include "core/errors.hpp"
#include "test_util.hpp"

namespace cavern {
namespace {

struct PatchCase {
  const char* target;
  const char* patch;
  const char* result;
};

class MergePatch : public ::testing::TestWithParam<PatchCase> {};

// The test vectors of RFC 7386, Appendix A.
TEST_P(MergePatch, MatchesRfc7386) {
  Json t = Json::parse(GetParam().target);
  merge_patch(t, Json::parse(GetParam().patch));
  EXPECT_EQ(t, Json::parse(GetParam().result));
}

INSTANTIATE_TEST_SUITE_P(
    Rfc7386, MergePatch,
    ::testing::Values(PatchCase{R"({"a":"b"})", R"({"a":"c"})", R"({"a":"c"})"},
                      PatchCase{R"({"a":"b"})", R"({"b":"c"})", R"({"a":"b","b":"c"})"},
                      PatchCase{R"({"a":"b"})", R"({"a":null})", R"({})"},
                      PatchCase{R"({"a":"b","b":"c"})", R"({"a":null})", R"({"b":"c"})"},
                      PatchCase{R"({"a":["b"]})", R"({"a":"c"})", R"({"a":"c"})"},
                      PatchCase{R"({"a":"c"})", R"({"a":["b"]})", R"({"a":["b"]})"},
                      PatchCase{R"({"a":{"b":"c"}})", R"({"a":{"b":"d","c":null}})",
                                R"({"a":{"b":"d"}})"},
                      PatchCase{R"({"a":[{"b":"c"}]})", R"({"a":[1]})", R"({"a":[1]})"},
                      PatchCase{R"(["a","b"])", R"(["c","d"])", R"(["c","d"])"},
                      PatchCase{R"({"a":"b"})", R"(["c"])", R"(["c"])"},
                      PatchCase{R"({"a":"foo"})", "null", "null"},
                      PatchCase{R"({"a":"foo"})", R"("bar")", R"("bar")"},
                      PatchCase{R"({"e":null})", R"({"a":1})", R"({"e":null,"a":1})"},
                      PatchCase{R"([1,2])", R"({"a":"b","c":null})", R"({"a":"b"})"},
                      PatchCase{"{}", R"({"a":{"bb":{"ccc":null}}})", R"({"a":{"bb":{}}})"}),
    [](const auto& p) { return "vector" + std::to_string(p.index); });

TEST(SetPointer, ParsesJsonElseTakesAString) {
  Json d = Json::parse(R"({"a": {"b": 1}, "l": [1, 2]})");
  set_pointer(d, "/a/b=2.5", "f");
  set_pointer(d, "/a/c=hello", "f");
  set_pointer(d, "/a/d=[1,2]", "f");
  set_pointer(d, "/l/1=7", "f");
  set_pointer(d, "/new/deep=true", "f");
  EXPECT_EQ(
      d,
      Json::parse(
          R"({"a": {"b": 2.5, "c": "hello", "d": [1, 2]}, "l": [1, 7], "new": {"deep": true}})"));
  EXPECT_THROW(set_pointer(d, "a=1", "f"), InputError);
  EXPECT_THROW(set_pointer(d, "/a/b/c=1", "f"), InputError);
  // A value that does not parse as JSON (a double overflow) is taken as a string.
  set_pointer(d, "/x=1e400", "f");
  EXPECT_EQ(d["x"], "1e400");
}

TEST(FormatDouble, RoundTripsExactly) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, 12345.678, -0.0, 5e-324}) {
    std::string s = format_double(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(format_double(NAN), "nan");
}

TEST(ParseJson, ReportsLineAndColumn) {
  try {
    parse_json_text("{\n  \"a\": 1,\n  \"b\": ]\n}", "x.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("x.json: line 3, column 8: not valid JSON", 0), 0u)
        << e.what();
  }
}

// Concurrent writers of one path (the threads here, runs sharing a cave cache in use) each
// write a temporary file of their own: no write fails, the file left is one writer's whole
// text, and no temporary file is left behind. With one temporary name for all, renames fail
// and texts mix.
TEST(WriteFileAtomic, ConcurrentWritersOfOnePathEachLandWhole) {
  test::TempDir tmp;
  const std::string path = tmp / "f.txt";
  constexpr int kThreads = 8, kWrites = 40;
  std::atomic<int> failures{0};
  std::vector<std::thread> writers;
  for (int i = 0; i < kThreads; ++i)
    writers.emplace_back([&, i] {
      const std::string text(size_t(20000 + 1000 * i), char('a' + i));
      for (int k = 0; k < kWrites; ++k) try {
          write_file_atomic(path, text);
        } catch (const std::exception&) {
          ++failures;
        }
    });
  for (auto& w : writers) w.join();
  EXPECT_EQ(failures.load(), 0);
  const std::string got = test::read_text(path);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got, std::string(got.size(), got[0]));
  EXPECT_EQ(got.size(), size_t(20000 + 1000 * (got[0] - 'a')));
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) {
    ++files;
    EXPECT_EQ(e.path().filename(), "f.txt");
  }
  EXPECT_EQ(files, 1u);
}

}  // namespace
}  // namespace cavern
