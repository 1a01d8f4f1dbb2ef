#include "box_spline.hpp"

namespace bccray {

namespace {

constexpr glm::dvec3 kDirections[4] = {{-1, 1, 1}, {1, -1, 1}, {1, 1, -1}, {1, 1, 1}};

// t with x = t.x b0 + t.y b1 + t.z b2 (Cramer's rule).
glm::dvec3 coordinatesIn(glm::dvec3 b0, glm::dvec3 b1, glm::dvec3 b2, glm::dvec3 x)
{
    const double det = glm::dot(b0, glm::cross(b1, b2));
    return {glm::dot(x, glm::cross(b1, b2)) / det, glm::dot(b0, glm::cross(x, b2)) / det,
            glm::dot(b0, glm::cross(b1, x)) / det};
}

} // namespace

double boxSplineByRecurrence(const std::array<int, 4>& m, glm::dvec3 x)
{
    int distinct[4];
    int nd = 0;
    int n = 0;
    for (int i = 0; i < 4; ++i) {
        n += m[i];
        if (m[i] > 0)
            distinct[nd++] = i;
    }
    if (nd < 3)
        return 0.0;
    const glm::dvec3 t =
        coordinatesIn(kDirections[distinct[0]], kDirections[distinct[1]], kDirections[distinct[2]], x);
    if (n == 3) {
        for (int b = 0; b < 3; ++b)
            if (!(t[b] >= 0.0 && t[b] < 1.0))
                return 0.0;
        const double det = glm::dot(kDirections[distinct[0]],
                                    glm::cross(kDirections[distinct[1]], kDirections[distinct[2]]));
        return 1.0 / glm::abs(det);
    }
    double sum = 0.0;
    for (int b = 0; b < nd; ++b) {
        const int i = distinct[b];
        std::array<int, 4> less = m;
        --less[i];
        const double ti = b < 3 ? t[b] : 0.0;
        if (ti != 0.0)
            sum += ti * boxSplineByRecurrence(less, x);
        sum += (double(m[i]) - ti) * boxSplineByRecurrence(less, x - kDirections[i]);
    }
    return sum / double(n - 3);
}

double quinticBoxSpline(glm::dvec3 x)
{
    return 4.0 * boxSplineByRecurrence({2, 2, 2, 2}, x + glm::dvec3(2.0));
}

glm::dvec3 quinticBoxSplineGradient(glm::dvec3 x)
{
    const glm::dvec3 c = x + glm::dvec3(2.0);
    glm::dvec3 along; // directional derivatives along xi_0, xi_1, xi_2
    for (int i = 0; i < 3; ++i) {
        std::array<int, 4> less = {2, 2, 2, 2};
        --less[i];
        along[i] = 4.0 * (boxSplineByRecurrence(less, c) - boxSplineByRecurrence(less, c - kDirections[i]));
    }
    // along_i = xi_i . g for the rows xi_0, xi_1, xi_2: solve the 3x3 system.
    const glm::dmat3 rows = glm::transpose(glm::dmat3(kDirections[0], kDirections[1], kDirections[2]));
    return glm::inverse(rows) * along;
}

} // namespace bccray
