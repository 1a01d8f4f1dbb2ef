#include "box_spline.hpp"

#include <cmath>
#include <limits>
#include <vector>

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

namespace {

// De Boor's recurrence, memoised: every term is M_{m'}(x - sum_i s_i xi_i) for multiplicities
// m' <= m and shifts s_i <= m_i - m'_i, so there are at most prod (m_i + 1)^2 distinct terms (1296
// for the quintic) where the plain recursion evaluates each of the up to 8^5 paths to them.
struct Recurrence
{
    std::array<int, 4> top;
    glm::dvec3 x0;
    std::vector<double> memo; // NaN: not yet evaluated

    int key(const std::array<int, 4>& m, const std::array<int, 4>& s) const
    {
        int k = 0;
        for (int i = 0; i < 4; ++i)
            k = k * (top[i] + 1) * (top[i] + 1) + m[i] * (top[i] + 1) + s[i];
        return k;
    }

    // x0 - sum_i s_i xi_i, subtracted in one fixed order (i, then each copy).
    glm::dvec3 point(const std::array<int, 4>& s) const
    {
        glm::dvec3 x = x0;
        for (int i = 0; i < 4; ++i)
            for (int c = 0; c < s[i]; ++c)
                x -= kDirections[i];
        return x;
    }

    double eval(const std::array<int, 4>& m, const std::array<int, 4>& s)
    {
        double& slot = memo[static_cast<std::size_t>(key(m, s))];
        if (!std::isnan(slot))
            return slot;
        slot = evalUncached(m, s);
        return slot;
    }

    double evalUncached(const std::array<int, 4>& m, const std::array<int, 4>& s)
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
        const glm::dvec3 x = point(s);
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
            std::array<int, 4> shifted = s;
            ++shifted[i];
            const double ti = b < 3 ? t[b] : 0.0;
            if (ti != 0.0)
                sum += ti * eval(less, s);
            sum += (double(m[i]) - ti) * eval(less, shifted);
        }
        return sum / double(n - 3);
    }
};

} // namespace

double boxSplineByRecurrence(const std::array<int, 4>& m, glm::dvec3 x)
{
    Recurrence r{m, x, {}};
    std::size_t states = 1;
    for (int i = 0; i < 4; ++i) {
        if (m[i] < 0)
            return 0.0;
        states *= static_cast<std::size_t>((m[i] + 1) * (m[i] + 1));
    }
    r.memo.assign(states, std::numeric_limits<double>::quiet_NaN());
    return r.eval(m, {0, 0, 0, 0});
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
