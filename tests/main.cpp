// SPDX-License-Identifier: MIT
// doctest's main, with three guards for running under CTest (one test case per CTest entry):
// a run that executes no test case fails (a filter that matches nothing would otherwise pass with
// exit code 0); a test case name with a character that CTest or doctest's filters split or match
// on (; , [ ] * ? \) fails every run, listing included; and a case that calls skip_test() makes the
// process exit with CTest's SKIP_RETURN_CODE (77), so CTest reports it as not run. With
// IPEND_TEST_RECORD_DIR set, the names of the executed cases go to a new file in that folder
// (one per process: concurrent ctest -j runs do not share a file); tests/run.sh counts them.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace ipend::test {
constexpr int skip_return_code = 77;  // tests/CMakeLists.txt: SKIP_RETURN_CODE
constexpr const char* forbidden_in_names = ";,[]*?\\";

namespace {
struct RunRecord {
  std::vector<std::string> executed;
  std::vector<std::string> bad_names;
  std::vector<std::string> skip_reasons;
  bool query = false;
};
RunRecord& record() {
  static RunRecord r;
  return r;
}

void check_name(const doctest::TestCaseData& tc) {
  const std::string name = tc.m_name;
  if (name.find_first_of(forbidden_in_names) != std::string::npos)
    record().bad_names.push_back(name);
}

// Listeners are deleted at the end of Context::run(): the results live in record().
struct Guard : doctest::IReporter {
  explicit Guard(const doctest::ContextOptions&) {}
  void report_query(const doctest::QueryData& q) override {
    record().query = true;
    for (unsigned i = 0; i < q.num_data; ++i) check_name(*q.data[i]);
  }
  void test_run_start() override {}
  void test_run_end(const doctest::TestRunStats&) override {}
  void test_case_start(const doctest::TestCaseData& tc) override {
    check_name(tc);
    record().executed.push_back(tc.m_name);
  }
  void test_case_reenter(const doctest::TestCaseData&) override {}
  void test_case_end(const doctest::CurrentTestCaseStats&) override {}
  void test_case_exception(const doctest::TestCaseException&) override {}
  void subcase_start(const doctest::SubcaseSignature&) override {}
  void subcase_end() override {}
  void log_assert(const doctest::AssertData&) override {}
  void log_message(const doctest::MessageData&) override {}
  // Every registered case is started or skipped; cases with doctest::skip() are guard fixtures
  // run only explicitly (--no-skip), so their names are checked only then.
  void test_case_skipped(const doctest::TestCaseData& tc) override {
    if (!tc.m_skip) check_name(tc);
  }
};
DOCTEST_REGISTER_LISTENER("ipend_guard", 1, Guard);

bool write_record(const char* dir, const std::string& program) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const std::string path = std::string(dir) + "/" + std::to_string(getpid()) + "_" +
                             std::to_string(attempt) + ".cases";
    std::FILE* f = std::fopen(path.c_str(), "wx");  // exclusive: never another run's file
    if (!f) {
      if (errno == EEXIST) continue;
      return false;
    }
    for (const std::string& name : record().executed)
      std::fprintf(f, "%s\t%s\n", program.c_str(), name.c_str());
    return std::fclose(f) == 0;
  }
  return false;
}
}  // namespace

/// Ends the current test case as skipped: the process exits with CTest's skip code, unless a
/// check failed. For tests whose dependency (the CLI, MuJoCo) was not found at configure time.
void skip_test(const std::string& why) {
  MESSAGE("skipped: " << why);
  record().skip_reasons.push_back(why);
}
}  // namespace ipend::test

int main(int argc, char** argv) {
  using ipend::test::record;
  doctest::Context context(argc, argv);
  int result = context.run();
  const std::string program = argc > 0 ? std::string(argv[0]) : std::string("?");
  const std::string base = program.substr(program.find_last_of('/') + 1);
  if (!record().bad_names.empty()) {
    for (const std::string& name : record().bad_names)
      std::cerr << base << ": test case name contains one of " << ipend::test::forbidden_in_names
                << " (CTest and doctest's filters split or match on them): \"" << name << "\"\n";
    return EXIT_FAILURE;
  }
  if (record().query || context.shouldExit()) return result;
  if (record().executed.empty()) {
    std::cerr << base << ": no test case matched the filters; nothing was tested\n";
    return EXIT_FAILURE;
  }
  if (const char* dir = std::getenv("IPEND_TEST_RECORD_DIR")) {
    if (!ipend::test::write_record(dir, base)) {
      std::cerr << base << ": cannot write the executed cases to " << dir << "\n";
      return EXIT_FAILURE;
    }
  }
  if (result == EXIT_SUCCESS && !record().skip_reasons.empty())
    result = ipend::test::skip_return_code;
  return result;
}
