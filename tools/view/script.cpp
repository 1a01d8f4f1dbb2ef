#include "script.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace bccray::view {

namespace {

bool number(std::istringstream& in, double& v)
{
    std::string word;
    if (!(in >> word))
        return false;
    std::size_t used = 0;
    try {
        v = std::stod(word, &used);
    } catch (const std::exception&) {
        return false;
    }
    return used == word.size() && std::isfinite(v);
}

} // namespace

Result<std::vector<ScriptEvent>> parseScript(const std::string& text, const std::string& name)
{
    std::vector<ScriptEvent> events;
    std::istringstream lines(text);
    std::string line;
    int n = 0;
    while (std::getline(lines, line)) {
        ++n;
        if (auto hash = line.find('#'); hash != std::string::npos)
            line.resize(hash);
        std::istringstream in(line);
        std::string verb;
        if (!(in >> verb))
            continue;
        ScriptEvent e;
        e.line = n;
        const std::string where = name + ":" + std::to_string(n) + ": ";
        auto bad = [&](const std::string& why) { return fail(where + why); };
        if (verb == "wait") {
            e.kind = ScriptEvent::Kind::Wait;
            if (!number(in, e.ms) || e.ms < 0.0)
                return bad("wait takes a duration in milliseconds (>= 0)");
        } else if (verb == "drag") {
            e.kind = ScriptEvent::Kind::Drag;
            if (!number(in, e.x0) || !number(in, e.y0) || !number(in, e.x1) || !number(in, e.y1))
                return bad("drag takes X0 Y0 X1 Y1 [MS] [left|right|middle]");
            e.ms = 300.0;
            std::string word;
            while (in >> word) {
                if (word == "left" || word == "right" || word == "middle")
                    e.button = word == "left" ? 0 : word == "right" ? 1 : 2;
                else {
                    std::istringstream w(word);
                    if (!number(w, e.ms) || e.ms < 0.0)
                        return bad("drag: '" + word + "' is neither a duration nor left, right or middle");
                }
            }
        } else if (verb == "scroll") {
            e.kind = ScriptEvent::Kind::Scroll;
            if (!number(in, e.amount))
                return bad("scroll takes a number of notches");
        } else if (verb == "key") {
            e.kind = ScriptEvent::Kind::Key;
            if (!(in >> e.text) || (e.text != "r" && e.text != "h" && e.text != "q" && e.text != "escape"))
                return bad("key takes r, h, q or escape");
        } else if (verb == "resize") {
            e.kind = ScriptEvent::Kind::Resize;
            double w = 0, h = 0;
            if (!number(in, w) || !number(in, h) || w < 1 || h < 1 || w > 16384 || h > 16384 || w != std::floor(w) ||
                h != std::floor(h))
                return bad("resize takes a width and a height in pixels (1..16384)");
            e.width = int(w);
            e.height = int(h);
        } else if (verb == "screenshot" || verb == "save-scene") {
            e.kind = verb == "screenshot" ? ScriptEvent::Kind::Screenshot : ScriptEvent::Kind::SaveScene;
            if (!(in >> e.text))
                return bad(verb + " takes a file name");
        } else if (verb == "scene") {
            e.kind = ScriptEvent::Kind::Scene;
            std::getline(in, e.text);
            if (e.text.find_first_not_of(" \t") == std::string::npos)
                return bad("scene takes a JSON object of scene keys");
        } else if (verb == "close") {
            e.kind = ScriptEvent::Kind::Close;
        } else {
            return bad("unknown event '" + verb + "' (wait, drag, scroll, key, resize, screenshot, save-scene, scene, close)");
        }
        std::string extra;
        if (in >> extra)
            return bad("unexpected '" + extra + "' after the event");
        events.push_back(e);
    }
    return events;
}

Result<std::vector<ScriptEvent>> loadScript(const std::string& path)
{
    std::ifstream in(path);
    if (!in)
        return fail(ErrorCode::io_error, "cannot open script " + path);
    std::stringstream text;
    text << in.rdbuf();
    if (in.bad())
        return fail(ErrorCode::io_error, "cannot read script " + path);
    return parseScript(text.str(), path);
}

} // namespace bccray::view
