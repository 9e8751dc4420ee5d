// SPDX-License-Identifier: MIT
#pragma once
/// gnuplot from the CLI (`ipend animate`, `ipend plot`): running `gnuplot script` with its
/// standard output (the image: the script says `set output` with no name) into a scratch file and
/// its messages into a log. No file name the user gave ever reaches gnuplot.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "files.hpp"

extern char** environ;

namespace ipend::cli::gnuplot {

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Refuses an output name whose extension names another image format than the one the command
/// writes (`format`: "GIF" or "PNG"): `animate -o x.png` would put GIF data under a .png name.
/// The extension is compared without case; a name without one, or with an extension that is no
/// image format (`.out`, `.partial`), is taken as it is: "-o: x.png: the name says a PNG image,
/// but animate writes a GIF; give a .gif name".
inline void check_image_name(const std::string& option, const std::string& path,
                             const std::string& command, const std::string& format) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  static const std::pair<const char*, const char*> known[] = {
      {".gif", "GIF"},  {".png", "PNG"},  {".jpg", "JPEG"}, {".jpeg", "JPEG"}, {".svg", "SVG"},
      {".pdf", "PDF"},  {".eps", "EPS"},  {".ps", "PostScript"}, {".bmp", "BMP"},
      {".tif", "TIFF"}, {".tiff", "TIFF"}, {".webp", "WebP"}};
  for (const auto& [suffix, name] : known)
    if (ext == suffix && format != name) {
      std::string wanted = format;
      for (char& c : wanted) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      throw UsageError(option + ": " + path + ": the name says a" +
                       (std::string("AEIOSaeio").find(name[0]) != std::string::npos ? "n " : " ") +
                       name + " image, but " + command + " writes a " + format + "; give a ." +
                       wanted + " name");
    }
}

/// Whether the file at `path` starts with the bytes `magic`.
inline bool starts_with(const std::string& path, const std::string& magic) {
  std::ifstream in(path, std::ios::binary);
  std::string head(magic.size(), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  return in.gcount() == static_cast<std::streamsize>(magic.size()) && head == magic;
}

/// The last non-empty line of text ("" if none).
inline std::string last_line(const std::string& text) {
  const std::size_t end = text.find_last_not_of("\r\n \t");
  if (end == std::string::npos) return "";
  const std::size_t start = text.rfind('\n', end);
  const std::size_t from = start == std::string::npos ? 0 : start + 1;
  return text.substr(from, end + 1 - from);
}

/// Runs `gnuplot script` with standard output into `image` and standard error into `log`; throws
/// on a missing gnuplot or a failed run, naming the output the run was for.
inline void run_gnuplot(const std::string& script, const std::string& image, const std::string& log,
                        const std::string& output) {
  const std::string missing =
      output + ": gnuplot not found on PATH (install it, e.g. Debian's gnuplot-nox)";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, image.c_str(), O_WRONLY | O_TRUNC, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(), O_WRONLY | O_TRUNC, 0);
  std::vector<std::string> args{"gnuplot", script};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err == ENOENT) throw UsageError(missing);
  if (err != 0) throw UsageError(output + ": cannot run gnuplot: " + std::strerror(err));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR)
      throw UsageError(output + ": waiting for gnuplot failed: " + std::strerror(errno));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  const std::string said = last_line(slurp(log));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127 && said.empty()) throw UsageError(missing);
  const std::string how = WIFEXITED(status)
                              ? "exit code " + std::to_string(WEXITSTATUS(status))
                              : "killed by signal " + std::to_string(WTERMSIG(status));
  throw UsageError(output + ": gnuplot failed (" + how + ")" + (said.empty() ? "" : ": " + said));
}

/// Draws `output` (the option `option`, -o by default) with the gnuplot script `script_text` (which writes its image to standard
/// output): the image goes to a scratch file beside `output`, the script and the log to scratch
/// files in the temporary folder (`prefix` names them); the image is renamed to `output` only
/// when gnuplot succeeded and it starts with `magic`, else `no_image` is thrown. Every scratch
/// file is removed on every path.
inline void render(const std::string& script_text, const std::string& output,
                   const std::string& prefix, const std::string& magic,
                   const std::string& no_image, const std::string& option = "-o") {
  TempFile image = TempFile::beside(output, option + ": " + output);
  const std::filesystem::path tmp = std::filesystem::temp_directory_path();
  TempFile script(tmp, prefix, "the gnuplot script in " + tmp.string());
  TempFile log(tmp, prefix + "log_", "the gnuplot log in " + tmp.string());
  {
    std::ofstream s(script.path(), std::ios::binary);
    s << script_text;
    errno = 0;
    s.flush();
    if (!s)
      throw UsageError(script.path() + ": cannot write: " +
                       (errno ? std::strerror(errno) : "the gnuplot script was not written"));
  }
  run_gnuplot(script.path(), image.path(), log.path(), output);
  if (!starts_with(image.path(), magic)) throw UsageError(output + ": " + no_image);
  image.publish(option, output);
}

}  // namespace ipend::cli::gnuplot
