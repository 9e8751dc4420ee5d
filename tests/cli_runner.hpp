// SPDX-License-Identifier: MIT
#pragma once
// Runs the built `ipend` tool (path in IPEND_CLI) as a separate process for the CLI tests.

#ifdef IPEND_CLI

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "support.hpp"

namespace ipend::test {

/// Exit code and captured output of one run.
struct Result {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline std::string quote(const std::string& s) { return "'" + s + "'"; }

/// Runs `ipend <args>` with stdout and stderr captured; stdin is empty unless args redirect it.
/// `env` (shell assignments such as "PATH=/nonexistent") applies to that run only.
inline Result ipend_cli(const std::string& args, const std::string& env = "") {
  const std::string out = temp_path("out"), err = temp_path("err");
  const std::string command = (env.empty() ? "" : env + " ") + quote(IPEND_CLI) + " " + args +
                              " >" + quote(out) + " 2>" + quote(err) +
                              (args.find('<') == std::string::npos ? " </dev/null" : "");
  const int status = std::system(command.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// A CSV file of numbers (a run, a plan): its header and rows.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  /// The index of the column `name` (a test failure if there is none).
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    FAIL("no column " << name);
    return 0;
  }
};

inline CsvTable read_csv_table(const std::string& text) {
  CsvTable c;
  std::istringstream in(text);
  std::string line, cell;
  std::getline(in, line);
  std::istringstream h(line);
  while (std::getline(h, cell, ',')) c.header.push_back(cell);
  while (std::getline(in, line)) {
    std::istringstream r(line);
    std::vector<double> row;
    while (std::getline(r, cell, ',')) row.push_back(std::stod(cell));
    REQUIRE(row.size() == c.header.size());
    c.rows.push_back(row);
  }
  return c;
}

/// Exit code 2, exactly one line on stderr that contains `part`, nothing on stdout.
inline void check_one_line_error(const Result& r, const std::string& part) {
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(r.out.empty());
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find(part) != std::string::npos);
}

/// A fresh empty folder (the tests check that nothing but their outputs is left in it), removed
/// with its contents at the end of the test case, also when a REQUIRE ends it early.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& name) : path_(temp_path(name)) {
    std::filesystem::create_directories(path_);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// The names in a folder, sorted.
inline std::vector<std::string> listing(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const std::filesystem::directory_entry& e : std::filesystem::directory_iterator(folder))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace ipend::test

#endif
