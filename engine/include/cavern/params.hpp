// Declarative, validated plugin parameters.
//
// A plugin describes its params once, as a table of (key, member, unit, doc, range); the
// same table parses JSON into a typed struct, rejects unknown keys, wrong types and
// out-of-range values with the key's JSON pointer, and prints the documentation that
// `cavern plugins` shows. Defaults are those of the default-constructed struct, so the
// documented defaults and the code defaults cannot drift apart.
//
//   struct MyParams { double gain = 2.0; std::vector<double> offset{0, 0, 0}; };
//   const cavern::ParamTable<MyParams>& table() {
//     static const cavern::ParamTable<MyParams> t{
//         cavern::number("gain", &MyParams::gain, "1/s", "feedback gain", cavern::positive()),
//         cavern::vector("offset", &MyParams::offset, "m", "offset", 3)};
//     return t;
//   }
//   MyParams p = table().parse(json);  // throws cavern::ParamError("/gain: expected ...")
#ifndef CAVERN_PARAMS_HPP
#define CAVERN_PARAMS_HPP

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace cavern {

using Json = nlohmann::json;

// An invalid parameter. what() starts with the JSON pointer of the offending key.
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A numeric range; bounds are inclusive unless the matching flag says otherwise.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const {
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  std::string text() const {
    std::ostringstream s;
    s << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    return s.str();
  }
};
inline Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
inline Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
inline Range between(double lo, double hi) { return {lo, hi, false, false}; }
inline Range any_number() { return {}; }

namespace detail {
inline std::string json_kind(const Json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}
inline std::string show(const Json& j) {
  std::string s = j.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}
inline double checked_number(const Json& j, const std::string& ptr, const Range& r) {
  if (!j.is_number()) throw ParamError(ptr + ": expected a number, got " + json_kind(j));
  double v = j.get<double>();
  if (!std::isfinite(v)) throw ParamError(ptr + ": expected a finite number, got " + show(j));
  if (!r.contains(v))
    throw ParamError(ptr + ": expected a number in " + r.text() + ", got " + show(j));
  return v;
}
}  // namespace detail

// One documented parameter of a params struct T.
template <class T>
struct ParamEntry {
  std::string key;
  std::string type;  // "number", "integer", "boolean", "string", "array", "object"
  std::string unit;
  std::string doc;
  bool required = false;
  std::function<void(const Json&, const std::string&, T&)> parse;
  std::function<Json(const T&)> get;
};

template <class T>
ParamEntry<T> number(std::string key, double T::*m, std::string unit, std::string doc,
                     Range range = {}) {
  ParamEntry<T> e{key, "number " + range.text(), std::move(unit), std::move(doc), false, {}, {}};
  e.parse = [m, range](const Json& j, const std::string& ptr, T& out) {
    out.*m = detail::checked_number(j, ptr, range);
  };
  e.get = [m](const T& t) { return Json(t.*m); };
  return e;
}

template <class T>
ParamEntry<T> integer(std::string key, int T::*m, std::string unit, std::string doc,
                      Range range = {}) {
  ParamEntry<T> e{key, "integer " + range.text(), std::move(unit), std::move(doc), false, {}, {}};
  e.parse = [m, range](const Json& j, const std::string& ptr, T& out) {
    double v = detail::checked_number(j, ptr, range);
    if (std::floor(v) != v || std::fabs(v) > 2e9)
      throw ParamError(ptr + ": expected an integer, got " + detail::show(j));
    out.*m = static_cast<int>(v);
  };
  e.get = [m](const T& t) { return Json(t.*m); };
  return e;
}

template <class T>
ParamEntry<T> boolean(std::string key, bool T::*m, std::string doc) {
  ParamEntry<T> e{key, "boolean", "", std::move(doc), false, {}, {}};
  e.parse = [m](const Json& j, const std::string& ptr, T& out) {
    if (!j.is_boolean())
      throw ParamError(ptr + ": expected a boolean, got " + detail::json_kind(j));
    out.*m = j.get<bool>();
  };
  e.get = [m](const T& t) { return Json(t.*m); };
  return e;
}

template <class T>
ParamEntry<T> string(std::string key, std::string T::*m, std::string doc,
                     std::vector<std::string> choices = {}) {
  std::string type = "string";
  if (!choices.empty()) {
    type += " (";
    for (size_t i = 0; i < choices.size(); ++i) type += (i ? "|" : "") + choices[i];
    type += ")";
  }
  ParamEntry<T> e{key, type, "", std::move(doc), false, {}, {}};
  e.parse = [m, choices, type](const Json& j, const std::string& ptr, T& out) {
    if (!j.is_string()) throw ParamError(ptr + ": expected a string, got " + detail::json_kind(j));
    std::string v = j.get<std::string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
      throw ParamError(ptr + ": expected one of " + type.substr(7) + ", got \"" + v + "\"");
    out.*m = v;
  };
  e.get = [m](const T& t) { return Json(t.*m); };
  return e;
}

// An array of numbers; `length` 0 accepts any non-empty length.
template <class T>
ParamEntry<T> vector(std::string key, std::vector<double> T::*m, std::string unit, std::string doc,
                     size_t length = 0, Range range = {}) {
  std::string type = "array of " + (length ? std::to_string(length) + " " : std::string()) +
                     "numbers " + range.text();
  ParamEntry<T> e{key, type, std::move(unit), std::move(doc), false, {}, {}};
  e.parse = [m, length, range](const Json& j, const std::string& ptr, T& out) {
    if (!j.is_array()) throw ParamError(ptr + ": expected an array, got " + detail::json_kind(j));
    if (length && j.size() != length)
      throw ParamError(ptr + ": expected " + std::to_string(length) + " numbers, got " +
                       std::to_string(j.size()));
    if (!length && j.empty()) throw ParamError(ptr + ": expected a non-empty array");
    std::vector<double> v;
    for (size_t i = 0; i < j.size(); ++i)
      v.push_back(detail::checked_number(j[i], ptr + "/" + std::to_string(i), range));
    out.*m = std::move(v);
  };
  e.get = [m](const T& t) { return Json(t.*m); };
  return e;
}

// An array of arrays of numbers (e.g. waypoints), each of `inner` numbers.
template <class T>
ParamEntry<T> matrix(std::string key, std::vector<std::vector<double>> T::*m, std::string unit,
                     std::string doc, size_t inner) {
  ParamEntry<T> e{key,
                  "array of [" + std::to_string(inner) + " numbers]",
                  std::move(unit),
                  std::move(doc),
                  false,
                  {},
                  {}};
  e.parse = [m, inner](const Json& j, const std::string& ptr, T& out) {
    if (!j.is_array()) throw ParamError(ptr + ": expected an array, got " + detail::json_kind(j));
    std::vector<std::vector<double>> v;
    for (size_t i = 0; i < j.size(); ++i) {
      const std::string p = ptr + "/" + std::to_string(i);
      if (!j[i].is_array() || j[i].size() != inner)
        throw ParamError(p + ": expected an array of " + std::to_string(inner) + " numbers");
      std::vector<double> row;
      for (size_t k = 0; k < inner; ++k)
        row.push_back(detail::checked_number(j[i][k], p + "/" + std::to_string(k), any_number()));
      v.push_back(std::move(row));
    }
    out.*m = std::move(v);
  };
  e.get = [m](const T& t) { return Json(t.*m); };
  return e;
}

// Any JSON object, validated later by the plugin (e.g. a nested model patch).
template <class T>
ParamEntry<T> object(std::string key, Json T::*m, std::string doc) {
  ParamEntry<T> e{key, "object", "", std::move(doc), false, {}, {}};
  e.parse = [m](const Json& j, const std::string& ptr, T& out) {
    if (!j.is_object()) throw ParamError(ptr + ": expected an object, got " + detail::json_kind(j));
    out.*m = j;
  };
  e.get = [m](const T& t) { return t.*m; };
  return e;
}

template <class T>
ParamEntry<T> required(ParamEntry<T> e) {
  e.required = true;
  return e;
}

// A member pointer of a base class as one of the derived class P, for the entries of params
// that several plugins' Params structs share through a common base:
// number("gain", member_of<P>(&Base::gain), ...).
template <class P, class B, class M>
constexpr M P::*member_of(M B::*m) {
  return static_cast<M P::*>(m);
}

// A params struct's table: parse, check, document, round-trip.
template <class T>
class ParamTable {
 public:
  ParamTable(std::initializer_list<ParamEntry<T>> entries) : entries_(entries) {}
  // Entries put together from parts shared between plugins (e.g. a common group of params).
  explicit ParamTable(std::vector<ParamEntry<T>> entries) : entries_(std::move(entries)) {}

  // Parses a JSON object; `base` prefixes every pointer in error messages.
  // `check`, if set, validates cross-field constraints after parsing and throws ParamError.
  T parse(const Json& j, const std::string& base = "") const {
    if (j.is_null()) return parse(Json::object(), base);
    if (!j.is_object())
      throw ParamError((base.empty() ? "/" : base) + ": expected an object of params, got " +
                       detail::json_kind(j));
    T out{};
    for (auto it = j.begin(); it != j.end(); ++it) {
      const ParamEntry<T>* e = find(it.key());
      if (!e) {
        std::string known;
        for (const auto& k : entries_) known += (known.empty() ? "" : ", ") + k.key;
        throw ParamError(base + "/" + it.key() + ": unknown key (known: " + known + ")");
      }
    }
    for (const auto& e : entries_) {
      auto it = j.find(e.key);
      if (it == j.end()) {
        if (e.required) throw ParamError(base + "/" + e.key + ": required key is missing");
        continue;
      }
      e.parse(*it, base + "/" + e.key, out);
    }
    if (check_) check_(out, base);
    return out;
  }

  T parse_text(const std::string& text, const std::string& base = "") const {
    Json j;
    try {
      j = text.empty() ? Json::object() : Json::parse(text);
    } catch (const std::exception& e) {
      throw ParamError((base.empty() ? "/" : base) + ": params are not valid JSON: " + e.what());
    }
    return parse(j, base);
  }

  Json to_json(const T& t) const {
    Json j = Json::object();
    for (const auto& e : entries_) j[e.key] = e.get(t);
    return j;
  }

  // JSON array of {key, type, unit, default, required, doc}, as `cavern plugins` prints it.
  std::string doc_json() const {
    Json a = Json::array();
    T d{};
    for (const auto& e : entries_)
      a.push_back({{"key", e.key},
                   {"type", e.type},
                   {"unit", e.unit},
                   {"default", e.required ? Json() : e.get(d)},
                   {"required", e.required},
                   {"doc", e.doc}});
    return a.dump();
  }

  ParamTable& with_check(std::function<void(const T&, const std::string&)> f) {
    check_ = std::move(f);
    return *this;
  }

  const std::vector<ParamEntry<T>>& entries() const { return entries_; }

 private:
  const ParamEntry<T>* find(const std::string& k) const {
    for (const auto& e : entries_)
      if (e.key == k) return &e;
    return nullptr;
  }
  std::vector<ParamEntry<T>> entries_;
  std::function<void(const T&, const std::string&)> check_;
};

}  // namespace cavern

#endif  // CAVERN_PARAMS_HPP
