// fuzz_tf - the transfer-function parser, and the table and evaluation of what it accepts.
#include <cstddef>
#include <cstdint>
#include <string>

#include "transfer_function.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace bccray;
    auto tf = TransferFunction::fromJson(std::string(reinterpret_cast<const char*>(data), size));
    if (!tf)
        return 0;
    const TfTable table = tf->tabulate(0.5, 64);
    (void)table;
    for (const TfPoint& p : tf->points)
        (void)tf->evaluate(p.value);
    return 0;
}
