// SPDX-License-Identifier: MIT
#pragma once
/// The CLI's files: reading an input with a cap per kind of file, checking an output path, a
/// scratch file with a unique name that removes itself, and writing through one (docs/CLI.md,
/// "Files").
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <istream>
#include <streambuf>
#include <string>
#include <system_error>
#include <vector>

#include "number_list.hpp"

namespace ipend::cli {

/// What an input file holds; each kind has a size cap (docs/CLI.md, "Files").
enum class FileKind { model, states, csv };

/// The most bytes read of a file of `kind`: 64 MiB for a model file (a 5000-link model is under
/// 2 MB), 256 MiB for a states file, 512 MiB for a CSV (run, plan, recorded input).
inline std::size_t file_cap(FileKind kind) {
  switch (kind) {
    case FileKind::model:
      return std::size_t{64} << 20;
    case FileKind::states:
      return std::size_t{256} << 20;
    case FileKind::csv:
      break;
  }
  return std::size_t{512} << 20;
}

inline const char* file_kind_name(FileKind kind) {
  switch (kind) {
    case FileKind::model:
      return "a model file";
    case FileKind::states:
      return "a states file";
    case FileKind::csv:
      break;
  }
  return "a CSV";
}

/// The first control byte of `path` other than none (0 if none): a newline or escape in a file
/// name is refused rather than handed on.
inline unsigned char control_byte(const std::string& path) {
  for (const char c : path)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return static_cast<unsigned char>(c);
  return 0;
}

/// Throws "<option>: the file name contains a control character (\x0a); refusing it" when
/// `path` has one (every path the CLI writes).
inline void refuse_control_characters(const std::string& option, const std::string& path) {
  const unsigned char c = control_byte(path);
  if (c == 0) return;
  static const char* hex = "0123456789abcdef";
  const char code[] = {'\\', 'x', hex[c >> 4], hex[c & 15], '\0'};
  throw UsageError(option + ": the file name contains a control character (" + code +
                   "); refusing it");
}

/// How an input path is named in messages: "<stdin>" for "-", else the path.
inline std::string input_name(const std::string& path) { return path == "-" ? "<stdin>" : path; }

/// The text of an input file ("-": standard input), at most file_cap(kind) bytes. Errors name the
/// file and the reason in one line: "nosuch.json: cannot open: No such file or directory",
/// "run.csv: cannot open: Is a directory", "/dev/zero: not a regular file (a device)", "big.csv:
/// larger than the 512 MiB ipend reads of a CSV (600 MB) (docs/CLI.md, \"Files\")". A CSV whose
/// first 1 MiB has no line end, or whose header line holds control bytes, is refused before the
/// rest is read ("not a CSV: ...").
inline std::string read_text(const std::string& path, FileKind kind = FileKind::model) {
  const bool standard_input = path == "-";
  const std::string name = input_name(path);
  const std::size_t cap = file_cap(kind);
  const auto too_large = [&](const std::string& size) {
    return UsageError(name + ": larger than the " + std::to_string(cap >> 20) +
                      " MiB ipend reads of " + file_kind_name(kind) + size +
                      " (docs/CLI.md, \"Files\")");
  };
  int fd = STDIN_FILENO;
  if (!standard_input) {
    errno = 0;
    fd = ::open(path.c_str(), O_RDONLY | O_NOCTTY);
    if (fd < 0) throw UsageError(name + ": cannot open: " + std::strerror(errno));
  }
  struct Closer {
    int fd;
    bool own;
    ~Closer() {
      if (own) ::close(fd);
    }
  } closer{fd, !standard_input};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw UsageError(name + ": cannot open: " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw UsageError(name + ": cannot open: Is a directory");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) || S_ISSOCK(st.st_mode)) {
    if (!(standard_input && isatty(fd)))
      throw UsageError(name + ": not a regular file (" +
                       (S_ISSOCK(st.st_mode) ? "a socket" : "a device") + ")");
  }
  std::string text;
  if (S_ISREG(st.st_mode)) {
    if (static_cast<unsigned long long>(st.st_size) > cap)
      throw too_large(
          " (" + std::to_string((static_cast<unsigned long long>(st.st_size) + 500000) / 1000000) +
          " MB)");
    text.reserve(static_cast<std::size_t>(st.st_size));
  }
  constexpr std::size_t chunk = std::size_t{1} << 20;
  std::vector<char> buffer(chunk);
  bool first_checked = kind != FileKind::csv;
  for (;;) {
    const ssize_t got = ::read(fd, buffer.data(), chunk);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw UsageError(name + ": cannot read: " + std::strerror(errno));
    }
    if (got == 0) break;
    if (text.size() + static_cast<std::size_t>(got) > cap) throw too_large("");
    text.append(buffer.data(), static_cast<std::size_t>(got));
    if (!first_checked && (text.size() >= chunk || text.find('\n') != std::string::npos)) {
      first_checked = true;
      const std::size_t end = text.find('\n');
      if (end == std::string::npos)
        throw UsageError(name + ": not a CSV: no line end in the first 1 MiB");
      for (std::size_t i = 0; i < end; ++i) {
        const auto c = static_cast<unsigned char>(text[i]);
        if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f)
          throw UsageError(name +
                           ": not a CSV: the header line holds control bytes (binary data?)");
      }
    }
  }
  return text;
}

/// An input stream over a text it owns (read_text's), without the copy an istringstream makes.
class TextStream : private std::streambuf, public std::istream {
 public:
  explicit TextStream(std::string text) : std::istream(this), text_(std::move(text)) {
    setg(text_.data(), text_.data(), text_.data() + text_.size());
  }

 private:
  std::string text_;
};

/// Whether a and b name the same file (an existing one, or the same path once normalised).
inline bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec)) return true;
  const std::filesystem::path pa = std::filesystem::weakly_canonical(a, ec);
  if (ec) return false;
  const std::filesystem::path pb = std::filesystem::weakly_canonical(b, ec);
  return !ec && pa == pb;
}

/// Checks an output path before anything is computed: no control characters, and none of the
/// `inputs` (the same file, however spelled): "-o: keep.json is an input file; refusing to
/// overwrite it".
inline void check_output(const std::string& option, const std::string& path,
                         const std::vector<std::string>& inputs) {
  refuse_control_characters(option, path);
  for (const std::string& in : inputs)
    if (!in.empty() && in != "-" && same_file(path, in))
      throw UsageError(option + ": " + path + " is an input file; refusing to overwrite it");
}

/// Whether `path` names an existing file that is neither a regular file nor a directory: a
/// device (/dev/null, /dev/full), a FIFO or a socket. Output to it is written into it: a scratch
/// file renamed over it would replace the device itself (run as root, `-o /dev/null` once made
/// /dev/null a regular file).
inline bool is_special_output(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

/// A file created with mkstemp from `folder/prefixXXXXXX` (a new, unique name: it never replaces
/// an existing file), removed on destruction unless published.
class TempFile {
 public:
  TempFile(const std::filesystem::path& folder, const std::string& prefix,
           const std::string& what) {
    const std::string pattern = (folder / (prefix + "XXXXXX")).string();
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    const int fd = mkstemp(buf.data());
    if (fd < 0) throw UsageError(what + ": cannot write: " + std::strerror(errno));
    ::close(fd);
    path_ = buf.data();
  }
  /// A scratch file beside `target` (same folder, so that publish is a rename): ".name.XXXXXX";
  /// for a device or FIFO target (is_special_output) one in the temporary folder, which
  /// publish copies into the target.
  static TempFile beside(const std::string& target, const std::string& what) {
    if (is_special_output(target))
      return TempFile(std::filesystem::temp_directory_path(), "ipend_output_", what);
    const std::filesystem::path p(target);
    const std::filesystem::path folder = p.has_parent_path() ? p.parent_path() : ".";
    return TempFile(folder, "." + p.filename().string() + ".", what);
  }
  TempFile(TempFile&& other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  TempFile& operator=(TempFile&&) = delete;
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }
  /// Moves the file to `target` (mode 0666 & ~umask, as a plain open gives; mkstemp made it
  /// 0600); it is then no longer removed. Throws naming `option` and `target` if that fails.
  void publish(const std::string& option, const std::string& target) {
    if (is_special_output(target)) {  // a device or FIFO: written into, never replaced
      copy_into(option, target);
      return;
    }
    const mode_t mask = umask(0);
    umask(mask);
    chmod(path_.c_str(), 0666 & ~mask);
    if (std::rename(path_.c_str(), target.c_str()) != 0)
      throw UsageError(option + ": " + target + ": cannot write: " + std::strerror(errno));
    path_.clear();
  }

 private:
  /// Copies the scratch file's bytes into `target` (opened for writing, not created).
  void copy_into(const std::string& option, const std::string& target) const {
    const auto fail = [&](int err) {
      return UsageError(option + ": " + target + ": cannot write: " + std::strerror(err));
    };
    const int in = ::open(path_.c_str(), O_RDONLY);
    if (in < 0) throw fail(errno);
    const int out = ::open(target.c_str(), O_WRONLY);
    if (out < 0) {
      const int err = errno;
      ::close(in);
      throw fail(err);
    }
    std::vector<char> buf(1 << 16);
    int err = 0;
    for (ssize_t n = 0; err == 0 && (n = ::read(in, buf.data(), buf.size())) != 0;) {
      if (n < 0) {
        if (errno != EINTR) err = errno;
        continue;
      }
      for (ssize_t done = 0; err == 0 && done < n;) {
        const ssize_t w = ::write(out, buf.data() + done, static_cast<std::size_t>(n - done));
        if (w >= 0)
          done += w;
        else if (errno != EINTR)
          err = errno;
      }
    }
    ::close(in);
    if (::close(out) != 0 && err == 0) err = errno;
    if (err != 0) throw fail(err);
  }

  std::string path_;
};

/// Writes a file through `write(stream)` to a scratch file beside `path` (TempFile::beside), then
/// renames it to `path`: a failure (an exception from `write`, a full disk) leaves no file and no
/// half-written one, and no input is ever overwritten. `option` names the command-line option in
/// errors; `inputs` are files the output must not replace.
template <typename Write>
void write_file_atomically(const std::string& option, const std::string& path,
                           const std::vector<std::string>& inputs, Write&& write) {
  check_output(option, path, inputs);
  TempFile scratch = TempFile::beside(path, option + ": " + path);
  {
    std::ofstream out(scratch.path(), std::ios::binary | std::ios::trunc);
    if (!out) throw UsageError(option + ": " + path + ": cannot write: " + std::strerror(errno));
    errno = 0;
    write(out);
    out.flush();
    if (!out)
      throw UsageError(option + ": " + path + ": cannot write: " +
                       (errno ? std::strerror(errno) : "the stream failed"));
  }
  scratch.publish(option, path);
}

}  // namespace ipend::cli
