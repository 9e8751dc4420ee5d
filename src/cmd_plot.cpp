// SPDX-License-Identifier: MIT
// `ipend plot RUN.csv -o run.png [--model MODEL.json]`: a PNG of a run CSV in two panels, x(t)
// and the angles θ_i(t), drawn by gnuplot from the script ipend/plot.hpp writes.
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
#include <ipend/json.hpp>
#include <ipend/plot.hpp>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

extern char** environ;

namespace {

using ipend::cli::UsageError;

struct Options {
  std::string run, model, output, title;
  ipend::PlotOptions plot;
};

/// A file created with mkstemp from `folder/prefixXXXXXX`, removed on destruction unless kept.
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
  const std::size_t end = text.find_last_not_of("\r\n \t");
  if (end == std::string::npos) return "";
  const std::size_t start = text.rfind('\n', end);
  const std::size_t from = start == std::string::npos ? 0 : start + 1;
  return text.substr(from, end + 1 - from);
}

/// Runs `gnuplot script` with standard output and error into `log`; throws on a missing gnuplot
/// or a failed run, naming the output the run was for.
void run_gnuplot(const std::string& script, const std::string& log, const std::string& output) {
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

void run(Options o) {
  try {
    ipend::detail::plot::require_plot_options(o.plot);
  } catch (const ipend::InvalidArgument& e) {
    throw UsageError(std::string("--") + e.what());  // "width: …" → "--width: …"
  }
  if (same_file(o.output, o.run))
    throw UsageError("-o: " + o.output + " is the run CSV; refusing to overwrite it");
  if (!o.model.empty() && same_file(o.output, o.model))
    throw UsageError("-o: " + o.output + " is the model file; refusing to overwrite it");
  int links = -1;
  std::string frame;
  if (!o.model.empty()) {
    const ipend::Description d = ipend::load_model(o.model);
    links = static_cast<int>(d.links.size());
    frame = std::string(ipend::to_string(d.frame.reference)) + "/" +
            ipend::to_string(d.frame.direction) + ", " + ipend::to_string(d.angles);
  }
  std::error_code ec;
  if (std::filesystem::is_directory(o.run, ec))
    throw UsageError(o.run + ": cannot read (is a directory)");
  std::ifstream in(o.run, std::ios::binary);
  if (!in) throw UsageError(o.run + ": cannot read (" + std::strerror(errno) + ")");
  const ipend::RunSeries series = ipend::read_run_series(in, o.run, links);
  const std::string name = std::filesystem::path(o.run).filename().string();
  o.plot.title = !o.title.empty() ? o.title
                 : o.model.empty()
                     ? name
                     : name + " (" + std::filesystem::path(o.model).filename().string() + ")";
  o.plot.angle_label = frame.empty() ? "angle [rad]" : "angle [rad] (" + frame + ")";

  const std::filesystem::path target(o.output);
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  TempFile png(folder, "." + target.filename().string() + ".", o.output);
  const std::string script_text = ipend::gnuplot_run_plot(series, o.plot, png.path());
  const std::filesystem::path tmp = std::filesystem::temp_directory_path();
  TempFile script(tmp, "ipend_plot_", "the gnuplot script in " + tmp.string());
  TempFile log(tmp, "ipend_plot_log_", "the gnuplot log in " + tmp.string());
  {
    std::ofstream s(script.path(), std::ios::binary);
    s << script_text;
    s.flush();
    if (!s) throw UsageError(script.path() + ": cannot write the gnuplot script");
  }
  run_gnuplot(script.path(), log.path(), o.output);
  if (slurp(png.path()).compare(0, 8, "\x89PNG\r\n\x1a\n") != 0)
    throw UsageError(o.output +
                     ": gnuplot wrote no PNG (does it have the pngcairo or png terminal? "
                     "`echo 'set terminal' | gnuplot`)");
  // mkstemp made the file private (0600); give it the mode a plain open would (0666 & ~umask).
  const mode_t mask = umask(0);
  umask(mask);
  chmod(png.path().c_str(), 0666 & ~mask);
  if (std::rename(png.path().c_str(), o.output.c_str()) != 0)
    throw UsageError(o.output + ": cannot write (" + std::strerror(errno) + ")");
  png.release();
}

const ipend::cli::Registration reg{
    {"plot", "Plot a run CSV (ipend simulate's) as a PNG: x(t) above, the angles below",
     [](CLI::App& app) {
       auto o = std::make_shared<Options>();
       app.footer(
           "Reads the columns t, x and theta1..thetaN of any CSV with that header (ipend "
           "simulate's, a swing-up plan; other columns are ignored) and draws two panels over t: "
           "the cart position x and every angle. With --model the CSV must have that model's "
           "number of angles, and the angle axis names its frame. Needs gnuplot (pngcairo, else "
           "png terminal; docs/SIMULATION.md).\n"
           "Example: ipend simulate examples/models/double.json --t-end 10 --pulse 0.2,0,0.1 -q "
           "-o run.csv && ipend plot run.csv -o run.png\n");
       app.add_option("run", o->run, "run CSV (header with t, x, theta1..thetaN)")->required();
       app.add_option("-o,--output", o->output, "PNG file to write")->required();
       app.add_option("--model", o->model, "model file (JSON) the run is of (optional)");
       app.add_option("--width", o->plot.width, "width [pixels] (default 1000)");
       app.add_option("--height", o->plot.height, "height [pixels] (default 600)");
       app.add_option("--title", o->title, "title (default: the CSV's file name)");
       return [o]() { run(*o); };
     }}};

}  // namespace
