// common_options.hpp - the flags that `render`, `probe` and later commands share: the volume
// (--synth, --res, --grid, --interp) and the backend (--backend, --device, --validate).
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace CLI {
class App; // <CLI/CLI.hpp> only where options are declared: it costs each file that includes it 5-10 s
}

#include "io/volume_io.hpp"
#include "render_setup.hpp"
#include "vulkan_backend.hpp"

namespace bccray::cli {

// Exit codes of the command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // the work could not be done (no device, Vulkan error)
inline constexpr int kExitUsage = 2;       // bad flags, values or input files
inline constexpr int kExitValidation = 3;  // --validate and the validation layer reported something

// Prints "bccray: error: message" and returns code.
int error(int code, const std::string& message);

// The volume: a file (--volume, with --raw-* for headerless data) or the synthetic ML, the grid it
// is rendered on (a CC file asked for on bcc is resampled with --filter), and the scheme.
struct VolumeOptions
{
    std::string file;
    std::string rawDims, rawType, rawEndian = "little", rawSpacing = "1,1,1";
    std::string synth = "ml";
    int res = 64;
    std::string grid; // "": the file's own lattice; bcc for the synthetic volume
    std::string interp;
    std::string filter = "bspline3";
    std::string nonFinite = "reject"; // NaN/Inf samples of a float file: reject or zero

    void add(CLI::App& cmd);
    // --raw-dims, --raw-type, --raw-endian, --raw-spacing (add() includes them).
    void addRawFlags(CLI::App& cmd);
    // Checks what can be checked before loading (names, raw layout).
    Result<void> check() const;
    // The named scheme on the grid (or the grid's default).
    Result<Scheme> scheme(Grid grid) const;
    // Reads or synthesises the volume, resampled to the asked grid; `note` (if given) receives a
    // line saying what was resampled.
    Result<Volume> load(std::string* note = nullptr) const;
};

// "cc" or "bcc" as a grid; the raw layout of --raw-dims and friends.
Result<Grid> gridNamed(const std::string& name);
Result<RawLayout> rawLayout(const VolumeOptions& o);

// A CC volume file for a command that resamples it to BCC itself (`bench --volume`, `bench
// --skipping`): loaded with the filter checked, a BCC file refused naming `command`.
Result<Volume> loadCcVolume(const std::string& file, const std::string& filter, const std::string& command);

// The user's cache directory for bccray (XDG base directories: the pipeline cache), created if
// missing; "" if there is none, and then runs go without a cache.
std::string pipelineCacheDir();

struct BackendOptions
{
    std::string backend = "vulkan";
    std::string device;
    bool validate = false;
    int threads = 0;
    bool noCache = false;
    std::string fetch = "auto"; // texel, packed (CC volumes also as packed neighbours), or auto

    void add(CLI::App& cmd);
    bool vulkan() const { return backend == "vulkan"; }
    // Contradictions between the flags.
    Result<void> check() const;
    // Opens the Vulkan session (with validation if asked).
    Result<std::unique_ptr<VulkanSession>> open() const;
    // open() for the Vulkan backend; a null session (and success) for the CPU backend.
    Result<std::unique_ptr<VulkanSession>> openIfVulkan() const;
};

// --shear-axis and --shear-sign: a forced stack/shear frame (the paper's Figure 8).
struct ShearOptions
{
    std::string axis, sign;

    void add(CLI::App& cmd);
    void apply(RenderSettings& rs) const;
};

// Values of `scheme` at `points`: on the session's device if there is one, else on the CPU.
Result<std::vector<float>> probeValues(VulkanSession* session, const Volume& vol, const ProbeFrame& at,
                                       Scheme scheme, const std::vector<glm::vec3>& points, int threads);

// Median, min and max of repeated timings.
struct Timing
{
    double median = 0.0, min = 0.0, max = 0.0;
};
Timing summarize(std::vector<double> ms);

// Milliseconds from t0 to now (steady clock).
double msSince(std::chrono::steady_clock::time_point t0);

// One number through a printf format ("%.2f"), for tables.
std::string fmt(const char* format, double v);

// After Vulkan work: kExitValidation with a message if the layer reported anything, else kExitOk.
int validationStatus(const VulkanSession* s, const char* what);

} // namespace bccray::cli
