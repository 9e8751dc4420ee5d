// SPDX-License-Identifier: MIT
// `ipend animate RUN.csv --model MODEL.json -o run.gif`: an animated GIF of a recorded run, drawn
// by gnuplot's `gif animate` terminal from the script ipend/animation.hpp writes.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ipend/animation.hpp>
#include <ipend/json.hpp>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

extern char** environ;

namespace {

struct Options {
  std::string run, model, output;
  ipend::AnimationOptions animation;
};

/// A file created with mkstemp from `folder/prefixXXXXXX`, removed on destruction unless kept.
class TempFile {
 public:
  TempFile(const std::filesystem::path& folder, const std::string& prefix,
           const std::string& what) {
    std::string pattern = (folder / (prefix + "XXXXXX")).string();
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    const int fd = mkstemp(buf.data());
    if (fd < 0)
      throw ipend::cli::UsageError(what + ": cannot write (" + std::strerror(errno) + ")");
    ::close(fd);
    path_ = buf.data();
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }
  void release() { path_.clear(); }

 private:
  std::string path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Whether a and b name the same file (an existing one, or the same path once normalised).
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec)) return true;
  const std::filesystem::path pa = std::filesystem::weakly_canonical(a, ec);
  if (ec) return false;
  const std::filesystem::path pb = std::filesystem::weakly_canonical(b, ec);
  return !ec && pa == pb;
}

/// The last non-empty line of text ("" if none).
std::string last_line(const std::string& text) {
  std::size_t end = text.find_last_not_of("\r\n \t");
  if (end == std::string::npos) return "";
  const std::size_t start = text.rfind('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1,
                     end + 1 - (start == std::string::npos ? 0 : start + 1));
}

/// Runs `gnuplot script` with standard output and error into `log`; throws on a missing gnuplot
/// or a failed run, naming the output the run was for.
void run_gnuplot(const std::string& script, const std::string& log, const std::string& output) {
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
  if (err == ENOENT)
    throw ipend::cli::UsageError(output +
                                 ": gnuplot not found on PATH (install it, e.g. Debian's "
                                 "gnuplot-nox)");
  if (err != 0)
    throw ipend::cli::UsageError(output + ": cannot run gnuplot (" + std::strerror(err) + ")");
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR)
      throw ipend::cli::UsageError(output + ": waiting for gnuplot failed (" +
                                   std::strerror(errno) + ")");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  const std::string how = WIFEXITED(status)
                              ? "exit code " + std::to_string(WEXITSTATUS(status))
                              : "killed by signal " + std::to_string(WTERMSIG(status));
  const std::string said = last_line(slurp(log));
  // gnuplot exits 127 when exec failed after the fork (posix_spawnp may report it that way).
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127 && said.empty())
    throw ipend::cli::UsageError(output +
                                 ": gnuplot not found on PATH (install it, e.g. Debian's "
                                 "gnuplot-nox)");
  throw ipend::cli::UsageError(output + ": gnuplot failed (" + how + ")" +
                               (said.empty() ? "" : ": " + said));
}

void run(const Options& o) {
  try {
    ipend::frame_delay(o.animation);
  } catch (const ipend::InvalidArgument& e) {
    throw ipend::cli::UsageError(std::string("--") + e.what());  // "fps: …" → "--fps: …"
  }
  if (same_file(o.output, o.model))
    throw ipend::cli::UsageError("-o: " + o.output +
                                 " is the model file; refusing to overwrite it");
  if (same_file(o.output, o.run))
    throw ipend::cli::UsageError("-o: " + o.output + " is the run CSV; refusing to overwrite it");
  const ipend::Model<double> model(ipend::cli::load_model(o.model));
  std::ifstream in(o.run);
  if (!in) throw ipend::cli::UsageError(o.run + ": cannot read (" + std::strerror(errno) + ")");
  const ipend::Motion motion = ipend::read_motion(in, model.links(), o.run);

  const std::filesystem::path target(o.output);
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  TempFile gif(folder, "." + target.filename().string() + ".", o.output);
  const std::string script_text = ipend::gnuplot_animation(model, motion, o.animation, gif.path());
  const std::filesystem::path tmp = std::filesystem::temp_directory_path();
  TempFile script(tmp, "ipend_animate_", "the gnuplot script in " + tmp.string());
  TempFile log(tmp, "ipend_animate_log_", "the gnuplot log in " + tmp.string());
  {
    std::ofstream s(script.path(), std::ios::binary);
    s << script_text;
    s.flush();
    if (!s) throw ipend::cli::UsageError(script.path() + ": cannot write the gnuplot script");
  }
  run_gnuplot(script.path(), log.path(), o.output);
  if (slurp(gif.path()).compare(0, 6, "GIF89a") != 0)
    throw ipend::cli::UsageError(o.output +
                                 ": gnuplot wrote no GIF (does it have the gif "
                                 "terminal? `echo 'set terminal' | gnuplot`)");
  // mkstemp made the file private (0600); give it the mode a plain open would (0666 & ~umask).
  const mode_t mask = umask(0);
  umask(mask);
  chmod(gif.path().c_str(), 0666 & ~mask);
  if (std::rename(gif.path().c_str(), o.output.c_str()) != 0)
    throw ipend::cli::UsageError(o.output + ": cannot write (" + std::strerror(errno) + ")");
  gif.release();
}

const ipend::cli::Registration reg{
    {"animate", "Draw a run CSV (ipend simulate's) as an animated GIF with gnuplot",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Reads t,x,theta1..thetaN (the first columns of the CSV; further columns are ignored), "
           "resamples them by linear interpolation at --fps and draws each frame to scale: the "
           "cart on its track, the links, the weights, the time. Plays at --speed times real "
           "time (the frame delay is 100/fps hundredths of a second, rounded). Needs gnuplot "
           "with its gif terminal (docs/SIMULATION.md).\n"
           "Example: ipend simulate examples/models/double.json --t-end 5 --pulse 0.2,0,0.1 -q "
           "-o run.csv && ipend animate run.csv --model examples/models/double.json -o run.gif");
       app.add_option("run", o->run, "run CSV (header t,x,theta1..thetaN,...)")->required();
       app.add_option("--model", o->model, "model file (JSON) the run is of")->required();
       app.add_option("-o,--output", o->output, "GIF file to write")->required();
       app.add_option("--fps", o->animation.fps, "frames per second, 0.01 to 50 (default 25)");
       app.add_option("--width", o->animation.width, "width [pixels] (default 640)");
       app.add_option("--height", o->animation.height, "height [pixels] (default 360)");
       app.add_option("--speed", o->animation.speed,
                      "run seconds per second of playback (default 1: real time)");
       return [o]() { run(*o); };
     }}};

}  // namespace
