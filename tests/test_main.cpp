// The doctest runner, which fails a run that selected no test case: ctest runs each case by name,
// and a name that doctest_discover_tests cut short (it splits at ';') would otherwise pass while
// testing nothing.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>

namespace {

int gCasesRun = 0;

struct CaseCounter : doctest::IReporter
{
    explicit CaseCounter(const doctest::ContextOptions&) {}
    void report_query(const doctest::QueryData&) override {}
    void test_run_start() override {}
    void test_run_end(const doctest::TestRunStats&) override {}
    void test_case_start(const doctest::TestCaseData&) override { ++gCasesRun; }
    void test_case_reenter(const doctest::TestCaseData&) override {}
    void test_case_end(const doctest::CurrentTestCaseStats&) override {}
    void test_case_exception(const doctest::TestCaseException&) override {}
    void subcase_start(const doctest::SubcaseSignature&) override {}
    void subcase_end() override {}
    void log_assert(const doctest::AssertData&) override {}
    void log_message(const doctest::MessageData&) override {}
    void test_case_skipped(const doctest::TestCaseData&) override {}
};

} // namespace

REGISTER_LISTENER("case-counter", 1, CaseCounter);

int main(int argc, char** argv)
{
    doctest::Context context(argc, argv);
    const int result = context.run();
    if (context.shouldExit())
        return result; // --help, --list-test-cases and the like
    if (result == 0 && gCasesRun == 0) {
        std::fprintf(stderr, "no test case matched the filters: a test name cut short, or a typo\n");
        return 1;
    }
    return result;
}
