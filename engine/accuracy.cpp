#include "accuracy.hpp"

#include <algorithm>
#include <cmath>

namespace bccray {

std::vector<glm::vec3> randomDomainPoints(std::size_t count, std::uint64_t seed)
{
    std::vector<glm::vec3> pts(count);
    std::uint64_t state = seed;
    auto next = [&state] {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return double(z >> 11) * 0x1.0p-53 * 2.0 - 1.0;
    };
    for (auto& p : pts) {
        const double x = next(), y = next(), z = next();
        p = glm::vec3(float(x), float(y), float(z));
    }
    return pts;
}

ReconstructionError reconstructionError(const std::vector<glm::vec3>& points, const std::vector<float>& values)
{
    ReconstructionError e;
    e.points = points.size();
    double sum = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const double d = double(values[i]) - marschnerLobb(glm::dvec3(points[i]));
        sum += d * d;
        e.max = std::max(e.max, std::abs(d));
    }
    e.rms = points.empty() ? 0.0 : std::sqrt(sum / double(points.size()));
    return e;
}

double bccSameSamplesScale()
{
    return std::cbrt(2.0) / std::sqrt(2.0);
}

} // namespace bccray
