// JSON input and output with the error discipline of the command line: every failure is a
// cavern::InputError of one line naming the file and a JSON pointer or line:column.
#ifndef CAVERN_CORE_JSON_IO_HPP
#define CAVERN_CORE_JSON_IO_HPP

#include <nlohmann/json.hpp>
#include <string>

namespace cavern {

using Json = nlohmann::json;

// Maximum nesting depth accepted in input files (deeper input is rejected before parsing).
constexpr int kMaxJsonDepth = 64;

// Parses text from `file` (used in messages). Rejects: empty input, syntax errors
// ("file: line L, column C: ..."), nesting deeper than kMaxJsonDepth, and numbers that do not
// fit a double (1E400) or are not finite, named by their JSON pointer.
Json parse_json_text(const std::string& text, const std::string& file);
Json read_json_file(const std::string& path);

// "/a/b" with value text: the value is parsed as JSON if it parses, else taken as a string.
// Creates intermediate objects; an array index may be an existing index or "-" (append).
void set_pointer(Json& doc, const std::string& assignment, const std::string& file);

// RFC 7386 JSON merge patch.
void merge_patch(Json& target, const Json& patch);

// Writes text to path through a temporary file in the same folder and a rename, so readers
// see either the old file or the complete new one. Concurrent writers of one path (processes
// or threads) each write their own temporary file; the last rename wins. Throws
// cavern::RuntimeError.
void write_file_atomic(const std::string& path, const std::string& text);

// A temporary name beside path no other writer uses: path + ".tmp<pid>-<n>".
std::string unique_temp_path(const std::string& path);

// Shortest text that reads back as the same double (used for deterministic CSV output).
std::string format_double(double v);

}  // namespace cavern

#endif  // CAVERN_CORE_JSON_IO_HPP
