#include "transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace bccray {

namespace {

// Point i of a function after `previous` (null for the first).
Result<void> checkPoint(std::size_t i, const TfPoint& pt, const TfPoint* previous)
{
    const std::string where = "transfer function point " + std::to_string(i);
    for (int c = 0; c < 5; ++c) {
        const double v = c == 0 ? pt.value : pt.rgba[c - 1];
        if (!std::isfinite(v))
            return fail(where + ": element " + std::to_string(c) + " is not finite");
        if (c == 0 && std::abs(v) > 1e30)
            return fail(where + ": value must lie within +-1e30 (the table is single precision)");
        if (c > 0 && (v < 0.0 || v > 1.0))
            return fail(where + ": colour and opacity must lie in [0, 1]");
    }
    if (previous && pt.value < previous->value)
        return fail(where + ": values must be non-decreasing");
    return {};
}

Result<void> checkSpan(const std::vector<TfPoint>& points)
{
    const double span = points.back().value - points.front().value;
    if (span > 0.0 && span < 1e-20 * std::max(1.0, std::abs(points.front().value)))
        return fail("transfer function values span " + std::to_string(span) +
                    ": too narrow for a single-precision table (make them equal for a step)");
    return {};
}

} // namespace

Result<void> TransferFunction::validate() const
{
    if (points.empty())
        return fail("transfer function has no points");
    for (std::size_t i = 0; i < points.size(); ++i)
        if (auto e = checkPoint(i, points[i], i == 0 ? nullptr : &points[i - 1]); !e)
            return e;
    return checkSpan(points);
}

glm::dvec4 TransferFunction::evaluate(double value) const
{
    if (points.empty())
        return glm::dvec4(0.0);
    if (value <= points.front().value)
        return points.front().rgba;
    for (std::size_t i = 1; i < points.size(); ++i) {
        const TfPoint& a = points[i - 1];
        const TfPoint& b = points[i];
        if (value < b.value) {
            const double t = (value - a.value) / (b.value - a.value);
            return a.rgba + t * (b.rgba - a.rgba);
        }
    }
    return points.back().rgba;
}

TfTable TransferFunction::tabulate(double stepCC, int entries) const
{
    TfTable table;
    const double lo = points.empty() ? 0.0 : points.front().value;
    const double hi = points.empty() ? 1.0 : points.back().value;
    const double width = hi > lo ? hi - lo : 1.0;
    table.start = float(lo);
    table.perUnit = float((entries - 1) / width);
    table.entries.resize(std::size_t(entries));
    for (int i = 0; i < entries; ++i) {
        glm::dvec4 c = evaluate(lo + width * i / (entries - 1));
        c.a = 1.0 - std::pow(1.0 - c.a, stepCC);
        table.entries[std::size_t(i)] = glm::vec4(c);
    }
    return table;
}

Result<TransferFunction> TransferFunction::fromJson(const std::string& text)
{
    nlohmann::json j;
    // Not only parse_error: a number beyond double's range is an out_of_range (found by fuzz_tf).
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        return fail(std::string("transfer function is not valid JSON: ") + e.what());
    }
    if (!j.is_array() || j.empty())
        return fail("transfer function must be a non-empty array [[value, r, g, b, a], ...]");
    TransferFunction tf;
    for (std::size_t i = 0; i < j.size(); ++i) {
        const auto& p = j[i];
        const std::string where = "transfer function point " + std::to_string(i);
        if (!p.is_array() || p.size() != 5)
            return fail(where + ": expected [value, r, g, b, a]");
        TfPoint pt;
        for (std::size_t c = 0; c < 5; ++c) {
            if (!p[c].is_number())
                return fail(where + ": element " + std::to_string(c) + " is not a number");
            (c == 0 ? pt.value : pt.rgba[int(c) - 1]) = p[c].get<double>();
        }
        if (auto e = checkPoint(i, pt, tf.points.empty() ? nullptr : &tf.points.back()); !e)
            return e.failure();
        tf.points.push_back(pt);
    }
    if (auto e = checkSpan(tf.points); !e)
        return e.failure();
    return tf;
}

Result<TransferFunction> TransferFunction::load(const std::string& path)
{
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        return fail(ErrorCode::io_error, path + ": is a directory, not a transfer function file");
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return fail(ErrorCode::io_error, "cannot open transfer function '" + path + "'");
    std::ostringstream ss;
    ss << in.rdbuf();
    auto tf = fromJson(ss.str());
    if (!tf)
        return fail(tf.failure(), path);
    return tf;
}

TransferFunction TransferFunction::defaultPreset()
{
    auto tf = fromJson(R"([
        [0.00, 0.00, 0.00, 0.00, 0.00],
        [0.22, 0.15, 0.35, 0.95, 0.00],
        [0.25, 0.15, 0.35, 0.95, 0.08],
        [0.28, 0.15, 0.35, 0.95, 0.00],
        [0.46, 1.00, 0.65, 0.20, 0.00],
        [0.50, 1.00, 0.65, 0.20, 0.70],
        [0.54, 1.00, 0.65, 0.20, 0.00],
        [0.72, 0.90, 0.20, 0.25, 0.00],
        [0.75, 0.90, 0.20, 0.25, 0.08],
        [0.78, 0.90, 0.20, 0.25, 0.00],
        [1.00, 0.00, 0.00, 0.00, 0.00]
    ])");
    return *tf;
}

} // namespace bccray
