// Error types shared by every stage. The CLI maps InputError to exit code 2 and everything else to 1.
#pragma once

#include <stdexcept>
#include <string>

namespace simready {

/// Bad input or usage: the message names the file, the line where there is one, and the problem.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& problem)
      : std::runtime_error(file + ": " + problem), file_(file), line_(0), problem_(problem) {}
  InputError(const std::string& file, long line, const std::string& problem)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " + problem),
        file_(file),
        line_(line),
        problem_(problem) {}

  const std::string& file() const { return file_; }
  /// 1-based line number, 0 when the problem is not tied to one line.
  long line() const { return line_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  long line_;
  std::string problem_;
};

}  // namespace simready
