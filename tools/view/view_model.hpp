// view_model.hpp - what `bccray view` shows and how input changes it: the scene as `bccray
// render` options (so that saving it gives a scene file that renders the same image), the
// transfer function being edited, the camera operations, and the requests the panel and the
// script make (reload, screenshot, save).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

#include "args.hpp"
#include "scene.hpp"
#include "transfer_function.hpp"

namespace bccray::view {

// The volume's values in bins over [lo, hi] (the panel draws them on a log scale).
struct Histogram
{
    double lo = 0.0, hi = 1.0;
    std::array<double, 128> counts{};
    double maxCount = 0.0;
};
Histogram histogramOf(const Volume& vol);

class ViewModel
{
public:
    using Clock = std::chrono::steady_clock;

    explicit ViewModel(const cli::RenderOptions& start, TransferFunction tf);

    cli::RenderOptions options;  // the scene (size = the window's), edited in place
    TransferFunction tf;         // the function being edited (options.tf follows it on save)
    Histogram histogram;
    std::string status;          // the last message for the panel (errors of its actions)
    Grid grid = Grid::BCC;       // the loaded volume's lattice
    glm::dvec3 boxMin{-1.0}, boxMax{1.0}; // its rendered region (the clip controls' range)

    // The scene changed: a new version, rendered reduced until the view has been at rest.
    void changed();
    // The volume, grid or scheme changed: reloaded before the next frame.
    void reload();
    std::uint64_t version() const { return version_; }
    bool reloadPending() const { return reload_; }
    void reloaded() { reload_ = false; }
    // Milliseconds since the last change.
    double sinceChange() const;

    // Camera operations, in window pixels (of a window `height` pixels high) and wheel notches.
    // The orbit camera stays an orbit (azimuth, elevation, distance: the scene file's numbers);
    // panning turns it into a look-at camera.
    void orbit(double dx, double dy);
    void zoom(double notches);
    void pan(double dx, double dy, int height, const Camera& current);
    void resetView();

    // The options with the edited transfer function inline.
    cli::RenderOptions scene() const;

    // Requests the loop carries out.
    std::string screenshotPath; // write the next at-rest frame there ("" = none)
    std::string saveScenePath;  // save the scene there ("" = none)
    bool closeRequested = false;
    bool panelVisible = true;

private:
    cli::RenderOptions initial_;
    std::uint64_t version_ = 1;
    bool reload_ = false;
    Clock::time_point lastChange_ = Clock::now();
};

} // namespace bccray::view
