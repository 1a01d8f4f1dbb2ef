#include "view_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <nlohmann/json.hpp>

namespace bccray::view {

namespace {

constexpr double kDegreesPerPixel = 0.4;

std::string vec3Text(glm::dvec3 v)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v.x, v.y, v.z);
    return buf;
}

glm::dvec3 parse(const std::string& s, glm::dvec3 fallback)
{
    auto v = cli::parseVec3("", s);
    return v ? *v : fallback;
}

} // namespace

Histogram histogramOf(const Volume& vol)
{
    Histogram h;
    h.lo = vol.minValue;
    h.hi = vol.maxValue > vol.minValue ? vol.maxValue : vol.minValue + 1.0;
    const std::size_t n = vol.sampleCount();
    const double scale = double(h.counts.size()) / (h.hi - h.lo);
    for (std::size_t i = 0; i < n; ++i) {
        const double v = vol.value(i);
        if (!std::isfinite(v))
            continue;
        const auto bin = std::clamp<long>(long((v - h.lo) * scale), 0, long(h.counts.size()) - 1);
        h.counts[std::size_t(bin)] += 1.0;
    }
    h.maxCount = *std::max_element(h.counts.begin(), h.counts.end());
    return h;
}

ViewModel::ViewModel(const cli::RenderOptions& start, TransferFunction f)
    : options(start), tf(std::move(f)), initial_(start)
{
}

void ViewModel::changed()
{
    ++version_;
    lastChange_ = Clock::now();
}

void ViewModel::reload()
{
    reload_ = true;
    changed();
}

double ViewModel::sinceChange() const
{
    return std::chrono::duration<double, std::milli>(Clock::now() - lastChange_).count();
}

void ViewModel::orbit(double dx, double dy)
{
    if (dx == 0.0 && dy == 0.0)
        return;
    cli::RenderOptions& o = options;
    if (o.eye.empty()) {
        o.orbit.azimuthDeg = std::remainder(o.orbit.azimuthDeg - dx * kDegreesPerPixel, 360.0);
        o.orbit.elevationDeg = std::clamp(o.orbit.elevationDeg + dy * kDegreesPerPixel, -89.0, 89.0);
    } else {
        // Look-at: turn the eye about the centre, about z and about the horizontal axis.
        const glm::dvec3 c = parse(o.center, glm::dvec3(0.0));
        glm::dvec3 d = parse(o.eye, c + glm::dvec3(0, -3, 0)) - c;
        const double r = glm::length(d);
        if (!(r > 0.0))
            return;
        double az = std::atan2(d.y, d.x) - dx * kDegreesPerPixel * std::numbers::pi / 180.0;
        double el = std::asin(std::clamp(d.z / r, -1.0, 1.0)) + dy * kDegreesPerPixel * std::numbers::pi / 180.0;
        el = std::clamp(el, -89.0 * std::numbers::pi / 180.0, 89.0 * std::numbers::pi / 180.0);
        d = r * glm::dvec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        o.eye = vec3Text(c + d);
        o.up = "0,0,1";
    }
    changed();
}

void ViewModel::zoom(double notches)
{
    if (notches == 0.0)
        return;
    const double f = std::pow(0.9, notches);
    cli::RenderOptions& o = options;
    if (o.eye.empty()) {
        o.orbit.distance = std::clamp(o.orbit.distance * f, 0.05, 100.0);
    } else {
        const glm::dvec3 c = parse(o.center, glm::dvec3(0.0));
        const glm::dvec3 e = parse(o.eye, c + glm::dvec3(0, -3, 0));
        o.eye = vec3Text(c + (e - c) * f);
    }
    changed();
}

void ViewModel::pan(double dx, double dy, int height, const Camera& cam)
{
    if ((dx == 0.0 && dy == 0.0) || height <= 0)
        return;
    const glm::dvec3 view = cam.center - cam.eye;
    const double dist = glm::length(view);
    if (!(dist > 0.0))
        return;
    const glm::dvec3 forward = view / dist;
    const glm::dvec3 right = glm::normalize(glm::cross(forward, cam.up));
    const glm::dvec3 up = glm::cross(right, forward);
    // The point under the pointer follows it, at the centre's depth.
    const double perPixel = 2.0 * dist * std::tan(0.5 * cam.fovDeg * std::numbers::pi / 180.0) / double(height);
    const glm::dvec3 shift = (-dx * right + dy * up) * perPixel;
    options.eye = vec3Text(cam.eye + shift);
    options.center = vec3Text(cam.center + shift);
    options.up = vec3Text(cam.up);
    changed();
}

void ViewModel::resetView()
{
    options.orbit = initial_.orbit;
    options.eye = initial_.eye;
    options.center = initial_.center;
    options.up = initial_.up;
    changed();
}

cli::RenderOptions ViewModel::scene() const
{
    cli::RenderOptions o = options;
    nlohmann::json points = nlohmann::json::array();
    for (const TfPoint& p : tf.points)
        points.push_back({p.value, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
    o.tf = points.dump();
    return o;
}

} // namespace bccray::view
