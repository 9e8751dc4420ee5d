// SPDX-License-Identifier: MIT
// libFuzzer target over the model-file reader (docs/FUZZING.md): bytes -> parse_json ->
// parse_model -> Model<double>. The documented outcome of bad input is an ipend::InvalidArgument
// naming the field (docs/MODEL_FILES.md); any other exception escapes and aborts, and so does a
// crash, a sanitizer report or a leak: each is a finding. A file that is accepted must also
// round-trip: to_json(d) written out and read back gives the same model file.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ipend/ipend.hpp>
#include <ipend/io/json.hpp>
#include <string>

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_model_file: %s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ipend::Description d;
  try {
    d = ipend::parse_model(ipend::parse_json(text));
  } catch (const ipend::InvalidArgument& e) {
    const std::string message = e.what();
    if (message.empty() || message.find('\n') != std::string::npos)
      finding("error message not one non-empty line", message);
    return 0;
  }
  // Accepted: the model builds (validate passed, so it must not throw), and it round-trips.
  try {
    const ipend::Model<double> model(d);
    ipend::Data<double> work(model);
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nv());
    ipend::mass_matrix(model, work, q);
  } catch (const std::exception& e) {
    finding("an accepted model file does not build", e.what());
  }
  const std::string written = ipend::to_json(d).dump();
  std::string again;
  try {
    again = ipend::to_json(ipend::parse_model(ipend::parse_json(written))).dump();
  } catch (const std::exception& e) {
    finding("to_json of an accepted model does not read back",
            std::string(e.what()) + " in " + written);
  }
  if (again != written) finding("to_json round trip differs", written + " vs " + again);
  return 0;
}
