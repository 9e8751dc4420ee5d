// SPDX-License-Identifier: MIT
// libFuzzer target over the CLI's number-list parser (src/number_list.hpp, docs/FUZZING.md):
// bytes -> parse_number_list("--q", text). The documented outcome of bad text is an
// ipend::cli::UsageError whose message is one line starting with the option; any other exception
// escapes and aborts, and so does a crash, a sanitizer report or a leak. An accepted list must
// hold only finite numbers, read back bit for bit from its shortest round-trip text, and agree
// with parse_number when the text is a single item.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ipend/core/check.hpp>
#include <string>

#include "number_list.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_number_list: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Eigen::VectorXd v;
  try {
    v = ipend::cli::parse_number_list("--q", text);
  } catch (const ipend::cli::UsageError& e) {
    const std::string message = e.what();
    if (message.rfind("--q: ", 0) != 0 || message.find('\n') != std::string::npos)
      finding("error message is not one line naming the option", message);
    return 0;
  }
  if (v.size() == 0) finding("an accepted list is empty", text);
  std::string written;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) finding("an accepted list holds a non-finite number", text);
    written += (i ? "," : "") + ipend::format_number(v(i));
  }
  Eigen::VectorXd again;
  try {
    again = ipend::cli::parse_number_list("--q", written);
  } catch (const std::exception& e) {
    finding("the shortest text of an accepted list does not read back", written + ": " + e.what());
  }
  if (again.size() != v.size()) finding("round trip changes the count", text + " -> " + written);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!same_bits(again(i), v(i))) finding("round trip changes a value", text + " -> " + written);
  if (v.size() == 1 && text.find(',') == std::string::npos) {
    double one = 0.0;
    try {
      one = ipend::cli::parse_number("--q", text);
    } catch (const std::exception& e) {
      finding("parse_number refuses a one-item list", text + ": " + e.what());
    }
    if (!same_bits(one, v(0))) finding("parse_number and parse_number_list differ", text);
  }
  return 0;
}
