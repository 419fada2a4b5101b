#include "core/json_io.hpp"

#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.hpp"

namespace cavern {
namespace {

std::string line_col(const std::string& text, size_t offset) {
  size_t line = 1, col = 1;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

// Calls f(i) for each character of the text that is outside a JSON string (and for the
// opening quote); f returns the index to continue after, or npos to stop and return i.
template <class F>
size_t scan_outside_strings(const std::string& text, F&& f) {
  bool in_string = false, escape = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escape)
        escape = false;
      else if (c == '\\')
        escape = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
      continue;
    }
    const size_t next = f(i);
    if (next == std::string::npos) return i;
    i = next;
  }
  return std::string::npos;
}

// Finds the first place where nesting exceeds kMaxJsonDepth.
size_t too_deep_at(const std::string& text) {
  int depth = 0;
  return scan_outside_strings(text, [&](size_t i) -> size_t {
    const char c = text[i];
    if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return std::string::npos;
    } else if (c == ']' || c == '}') {
      --depth;
    }
    return i;
  });
}

// The first number token that overflows a double, or npos.
size_t overflow_at(const std::string& text) {
  return scan_outside_strings(text, [&](size_t i) -> size_t {
    const char c = text[i];
    if (c != '-' && !(c >= '0' && c <= '9')) return i;
    size_t j = i;
    while (j < text.size() && std::strchr("+-0123456789.eE", text[j])) ++j;
    const double v = std::strtod(text.substr(i, j - i).c_str(), nullptr);
    return std::isfinite(v) ? j - 1 : std::string::npos;
  });
}

void check_finite(const Json& j, const std::string& ptr, const std::string& file) {
  if (j.is_number_float() && !std::isfinite(j.get<double>()))
    throw InputError(
        located(file, ptr.empty() ? "/" : ptr, "number out of range (expected a finite double)"));
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      std::string key = it.key();
      // RFC 6901 escaping
      std::string esc;
      for (char c : key) esc += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
      check_finite(*it, ptr + "/" + esc, file);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) check_finite(j[i], ptr + "/" + std::to_string(i), file);
  }
}

}  // namespace

Json parse_json_text(const std::string& text, const std::string& file) {
  size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw InputError(located(file, "", "empty file (expected JSON)"));
  size_t deep = too_deep_at(text);
  if (deep != std::string::npos)
    throw InputError(located(file, line_col(text, deep),
                             "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels"));
  Json j;
  try {
    j = Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports a byte offset; its message repeats it, keep only the reason.
    std::string what = e.what();
    auto pos = what.find(": syntax error");
    std::string reason = pos == std::string::npos ? what : what.substr(pos + 2);
    size_t off = e.byte > 0 ? e.byte - 1 : 0;
    throw InputError(located(file, line_col(text, off), "not valid JSON: " + reason));
  } catch (const nlohmann::json::out_of_range& e) {
    size_t at = overflow_at(text);
    if (at != std::string::npos)
      throw InputError(
          located(file, line_col(text, at), "number out of range (expected a finite double)"));
    throw InputError(located(file, "", std::string("not valid JSON: ") + e.what()));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(located(file, "", std::string("not valid JSON: ") + e.what()));
  }
  check_finite(j, "", file);
  return j;
}

Json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(located(path, "", "cannot open file"));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_json_text(ss.str(), path);
}

void set_pointer(Json& doc, const std::string& assignment, const std::string& file) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos || assignment.empty() || assignment[0] != '/')
    throw InputError(located(file, "--set " + assignment, "expected /json/pointer=VALUE"));
  std::string ptr = assignment.substr(0, eq);
  std::string value_text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(value_text);
  } catch (...) {
    value = value_text;
  }
  if (value.is_number_float() && !std::isfinite(value.get<double>()))
    throw InputError(located(file, ptr, "number out of range (expected a finite double)"));
  try {
    Json::json_pointer jp(ptr);
    // Refuse to index into a scalar: that would silently replace it with an object.
    Json::json_pointer parent = jp.parent_pointer();
    if (!parent.empty() && doc.contains(parent) && !doc.at(parent).is_structured())
      throw InputError(located(file, ptr, "cannot set a key inside a non-object value"));
    doc[jp] = value;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(located(file, ptr, std::string("cannot set: ") + e.what()));
  }
}

void merge_patch(Json& target, const Json& patch) {
  if (!patch.is_object()) {
    target = patch;
    return;
  }
  if (!target.is_object()) target = Json::object();
  for (auto it = patch.begin(); it != patch.end(); ++it) {
    if (it->is_null())
      target.erase(it.key());
    else
      merge_patch(target[it.key()], *it);
  }
}

std::string unique_temp_path(const std::string& path) {
  static std::atomic<unsigned long> next{0};
  return path + ".tmp" + std::to_string(::getpid()) + "-" + std::to_string(next++);
}

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  fs::path p(path);
  const fs::path tmp = unique_temp_path(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RuntimeError(located(tmp.string(), "", "cannot write file"));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw RuntimeError(located(tmp.string(), "", "write failed"));
  }
  std::error_code ec;
  fs::rename(tmp, p, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw RuntimeError(located(path, "", "cannot rename temporary file into place"));
  }
}

std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace cavern
