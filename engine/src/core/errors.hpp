// Error types shared by the whole engine and how they map to exit codes.
#ifndef CAVERN_CORE_ERRORS_HPP
#define CAVERN_CORE_ERRORS_HPP

#include <stdexcept>
#include <string>

namespace cavern {

// Bad input from the user: a scenario, a mesh, a flag. Exit code 2.
// what() is one line: "<file>: <json pointer or line:col>: <what was expected>".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Something failed while running (a plugin fault that cannot be absorbed, an I/O error).
// Exit code 1.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "<file>: <ptr>: <msg>" with empty parts left out.
std::string located(const std::string& file, const std::string& where, const std::string& msg);

}  // namespace cavern

#endif  // CAVERN_CORE_ERRORS_HPP
