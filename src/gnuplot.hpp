// SPDX-License-Identifier: MIT
#pragma once
/// gnuplot from the CLI (`ipend animate`, `ipend plot`): a scratch file that removes itself, the
/// same-file test for -o, and running `gnuplot script` with its output in a log.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include "number_list.hpp"

extern char** environ;

namespace ipend::cli::gnuplot {

/// A file created with mkstemp from `folder/prefixXXXXXX`, removed on destruction unless published.
class TempFile {
 public:
  TempFile(const std::filesystem::path& folder, const std::string& prefix,
           const std::string& what) {
    const std::string pattern = (folder / (prefix + "XXXXXX")).string();
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    const int fd = mkstemp(buf.data());
    if (fd < 0) throw UsageError(what + ": cannot write (" + std::strerror(errno) + ")");
    ::close(fd);
    path_ = buf.data();
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }
  /// Moves the file to `target` (mode 0666 & ~umask, as a plain open gives; mkstemp made it
  /// 0600); it is then no longer removed. Throws naming `target` if the rename fails.
  void publish(const std::string& target) {
    const mode_t mask = umask(0);
    umask(mask);
    chmod(path_.c_str(), 0666 & ~mask);
    if (std::rename(path_.c_str(), target.c_str()) != 0)
      throw UsageError(target + ": cannot write (" + std::strerror(errno) + ")");
    path_.clear();
  }

 private:
  std::string path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Whether a and b name the same file (an existing one, or the same path once normalised).
inline bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec)) return true;
  const std::filesystem::path pa = std::filesystem::weakly_canonical(a, ec);
  if (ec) return false;
  const std::filesystem::path pb = std::filesystem::weakly_canonical(b, ec);
  return !ec && pa == pb;
}

/// The last non-empty line of text ("" if none).
inline std::string last_line(const std::string& text) {
  const std::size_t end = text.find_last_not_of("\r\n \t");
  if (end == std::string::npos) return "";
  const std::size_t start = text.rfind('\n', end);
  const std::size_t from = start == std::string::npos ? 0 : start + 1;
  return text.substr(from, end + 1 - from);
}

/// Runs `gnuplot script` with standard output and error into `log`; throws on a missing gnuplot
/// or a failed run, naming the output the run was for.
inline void run_gnuplot(const std::string& script, const std::string& log,
                        const std::string& output) {
  const std::string missing =
      output + ": gnuplot not found on PATH (install it, e.g. Debian's gnuplot-nox)";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_TRUNC, 0);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<std::string> args{"gnuplot", script};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err == ENOENT) throw UsageError(missing);
  if (err != 0) throw UsageError(output + ": cannot run gnuplot (" + std::strerror(err) + ")");
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR)
      throw UsageError(output + ": waiting for gnuplot failed (" + std::strerror(errno) + ")");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  const std::string said = last_line(slurp(log));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127 && said.empty()) throw UsageError(missing);
  const std::string how = WIFEXITED(status)
                              ? "exit code " + std::to_string(WEXITSTATUS(status))
                              : "killed by signal " + std::to_string(WTERMSIG(status));
  throw UsageError(output + ": gnuplot failed (" + how + ")" + (said.empty() ? "" : ": " + said));
}

}  // namespace ipend::cli::gnuplot
