// fuzz_scene - the scene-file parser, then what --save-scene writes of what it accepts (which
// reparses the compound values), and the inline transfer function.
#include <cstddef>
#include <cstdint>
#include <string>

#include "scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace bccray;
    cli::RenderOptions o;
    if (!cli::applyScene(std::string(reinterpret_cast<const char*>(data), size), "/fuzz/scene.json", o))
        return 0;
    if (!o.tf.empty() && o.tf[0] == '[')
        (void)TransferFunction::fromJson(o.tf);
    if (auto j = cli::sceneJson(o, TransferFunction::defaultPreset()))
        (void)j->dump(2);
    return 0;
}
