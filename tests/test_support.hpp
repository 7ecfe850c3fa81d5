// Shared helpers for the test suite: where the real models are, scratch folders, running the CLI.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace simready::test {

/// The real models: $SIMREADY_DATA_DIR, else ../shared/data beside the repository.
inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SIMREADY_DATA_DIR"); env && *env) return env;
  return SIMREADY_DEFAULT_DATA_DIR;
}

/// A GoogleTest parameter name from a model path: its stem, every other character than a letter or
/// digit replaced by '_'.
inline std::string test_name_from_path(const std::string& path) {
  std::string s = std::filesystem::path(path).stem().string();
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

/// Path of a real model; skips the calling test with a notice when the data folder is absent.
#define SIMREADY_REQUIRE_MODEL(var, relative)                                                      \
  const std::string var = (::simready::test::data_dir() / (relative)).string();                   \
  if (!std::filesystem::exists(var))                                                              \
  GTEST_SKIP() << "real model not found: " << var << " (set SIMREADY_DATA_DIR to the data folder)"

/// A fresh, empty scratch folder for the current test.
inline std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("simready-test-" + std::to_string(::getpid())) /
                              (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};

/// Runs build/simready with \p args (a shell-quoted string), capturing stdout and stderr.
inline CliResult run_cli(const std::string& args) {
  // Not scratch_dir(): that would wipe the input files the test just wrote.
  static int call = 0;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("simready-test-" + std::to_string(::getpid())) /
                                    (std::string(info->test_suite_name()) + "." + info->name() + ".cli" + std::to_string(call++));
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string command = std::string("'") + SIMREADY_CLI_PATH + "' " + args + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int status = std::system(command.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

}  // namespace simready::test
