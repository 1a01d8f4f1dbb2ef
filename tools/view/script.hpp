// script.hpp - `bccray view --script FILE`: timed input for testing the viewer without a person.
// One event per line ('#' starts a comment); each starts when the one before has finished:
//
//   wait MS                          keep rendering for MS milliseconds
//   drag X0 Y0 X1 Y1 [MS] [BUTTON]   move the pointer from (X0, Y0) to (X1, Y1) in window pixels
//                                    over MS milliseconds (default 300) with BUTTON held: left
//                                    (orbit, the default), right (pan) or middle (pan)
//   scroll DY                        the wheel, DY notches (positive: zoom in)
//   key NAME                         a key: r (reset the view), h (panel on/off), q or escape (close)
//   resize W H                       ask the window system for a W x H window
//   screenshot FILE                  once the view is at rest and refined, the presented image to FILE (PNG)
//   save-scene FILE                  the current scene to FILE (`bccray render --scene FILE` reproduces it)
//   scene JSON                       apply a scene fragment (the keys of a scene file, on one line:
//                                    {"grid": "cc", "interp": "catmull-rom"}), as the panel would
//   close                            close the window (the viewer exits)
#pragma once

#include <string>
#include <vector>

#include "result.hpp"

namespace bccray::view {

struct ScriptEvent
{
    enum class Kind
    {
        Wait,
        Drag,
        Scroll,
        Key,
        Resize,
        Screenshot,
        SaveScene,
        Scene,
        Close
    };
    Kind kind = Kind::Wait;
    double ms = 0.0;              // wait, drag
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0; // drag
    int button = 0;               // drag: 0 left, 1 right, 2 middle
    double amount = 0.0;          // scroll
    int width = 0, height = 0;    // resize
    std::string text;             // key name, file, scene fragment
    int line = 0;
};

// Parses a script; an error names the line.
Result<std::vector<ScriptEvent>> parseScript(const std::string& text, const std::string& name);
Result<std::vector<ScriptEvent>> loadScript(const std::string& path);

} // namespace bccray::view
