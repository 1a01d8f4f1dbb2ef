// box_spline_tables - writes shaders/shared/box_spline_tables.h, the piecewise-polynomial form of
// the quintic 8-direction box spline (engine/box_spline.hpp) that the bcc box-spline scheme
// evaluates at run time (shaders/shared/recon_box.h). Run by hand when the form changes:
//   cmake --build build --target box_spline_tables && build/box_spline_tables > shaders/shared/box_spline_tables.h
// (the test box_spline_tables_current fails while the committed file differs from its output).
//
//
// The scheme reflects q about its nearest lattice point p into one wedge of the Voronoi cell:
// q - p = S r with S a signed permutation and r1 >= r2 >= r3 >= 0, r1 <= 1, r1 + r2 + r3 <= 3/2
// (half units). phi is symmetric under every signed permutation, so the value is
// sum_d c_{p + S d} phi(r - d) over the lattice offsets d whose support meets that region. This
// program finds them (exactly 32, by enumeration at 10^6 random r) and, for each, fits phi(r - d)
// by least squares (Householder QR, in double) to 600 evaluations of the recurrence as one
// polynomial of degree 5 in u = r - (0.625, 0.375, 0.125): over the whole region each term lies in
// one polynomial piece of phi under one signed permutation, which the fit proves by reproducing
// 300 further points to 1e-12 (the 32 then also sum to one to 1e-12). Coefficients below 1e-12
// are set to zero. It writes each term and its gradient (the exact derivative polynomials, degree
// 4) as straight-line Horner code with literal constants, and the offsets as an X-macro list: no
// table is indexed at run time (a dynamically indexed constant array costs lavapipe a copy per
// access). The file holds data only; recon_box.h sums the terms.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "box_spline.hpp"

namespace {

constexpr int kDegree = 5;
constexpr int kTerms = 56;  // monomials of degree <= 5 in 3 variables

// Exponents in the order the Horner code consumes coefficients: i (of u.x) descending, then j (of
// u.y) descending, then k (of u.z) descending, i + j + k <= degree.
std::vector<std::array<int, 3>> hornerOrder(int degree)
{
    std::vector<std::array<int, 3>> e;
    for (int i = degree; i >= 0; --i)
        for (int j = degree - i; j >= 0; --j)
            for (int k = degree - i - j; k >= 0; --k)
                e.push_back({i, j, k});
    return e;
}

double monomial(glm::dvec3 u, const std::array<int, 3>& e)
{
    return std::pow(u.x, e[0]) * std::pow(u.y, e[1]) * std::pow(u.z, e[2]);
}

// Least squares by Householder QR: a is rows x cols, row-major.
std::vector<double> leastSquares(std::vector<double> a, std::vector<double> b, int rows, int cols)
{
    for (int c = 0; c < cols; ++c) {
        double norm = 0.0;
        for (int r = c; r < rows; ++r)
            norm += a[r * cols + c] * a[r * cols + c];
        norm = std::sqrt(norm);
        const double alpha = a[c * cols + c] > 0 ? -norm : norm;
        std::vector<double> v(rows, 0.0);
        for (int r = c; r < rows; ++r)
            v[r] = a[r * cols + c];
        v[c] -= alpha;
        double vv = 0.0;
        for (int r = c; r < rows; ++r)
            vv += v[r] * v[r];
        if (vv == 0.0)
            continue;
        for (int cc = c; cc < cols; ++cc) {
            double s = 0.0;
            for (int r = c; r < rows; ++r)
                s += v[r] * a[r * cols + cc];
            s = 2.0 * s / vv;
            for (int r = c; r < rows; ++r)
                a[r * cols + cc] -= s * v[r];
        }
        double s = 0.0;
        for (int r = c; r < rows; ++r)
            s += v[r] * b[r];
        s = 2.0 * s / vv;
        for (int r = c; r < rows; ++r)
            b[r] -= s * v[r];
    }
    std::vector<double> x(cols, 0.0);
    for (int c = cols - 1; c >= 0; --c) {
        double s = b[c];
        for (int cc = c + 1; cc < cols; ++cc)
            s -= a[c * cols + cc] * x[cc];
        x[c] = s / a[c * cols + c];
    }
    return x;
}


// Horner form of `coef` (hornerOrder(degree)) in u, fully parenthesised so that both languages
// evaluate it in one order: sum_i u.x^i (sum_j u.y^j (sum_k u.z^k c_ijk)). Zero coefficients are
// left out ("" is zero): leading ones lower the degree, inner ones leave a bare product; for
// finite u that changes no bit of the result.
std::string constant(double c)
{
    if (float(c) == 0.0f)
        return "";
    char b[40];
    std::snprintf(b, sizeof b, "BCC_K(0x%08xu)", std::bit_cast<std::uint32_t>(float(c)));
    return b;
}
std::string horner(const std::vector<std::string>& highestFirst, const char* var)
{
    std::string s;
    for (const std::string& e : highestFirst) {
        if (s.empty())
            s = e;
        else if (e.empty())
            s = "(" + s + " * " + var + ")";
        else
            s = "(" + s + " * " + var + " + " + e + ")";
    }
    return s;
}
std::string hornerPolynomial(const std::vector<double>& coef, int degree)
{
    std::size_t n = 0;
    std::vector<std::string> inU;
    for (int i = degree; i >= 0; --i) {
        std::vector<std::string> inV;
        for (int j = degree - i; j >= 0; --j) {
            std::vector<std::string> inW;
            for (int k = degree - i - j; k >= 0; --k)
                inW.push_back(constant(coef[n++]));
            inV.push_back(horner(inW, "u.z"));
        }
        inU.push_back(horner(inV, "u.y"));
    }
    const std::string p = horner(inU, "u.x");
    return p.empty() ? "0.0f" : p;
}

} // namespace

int main()
{
    const auto order = hornerOrder(kDegree);
    const auto gradOrder = hornerOrder(kDegree - 1);
    std::mt19937_64 rng(20261215);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    // r: the wedge of the Voronoi cell, r1 >= r2 >= r3 >= 0, r1 <= 1, r1 + r2 + r3 <= 3/2 (half units).
    auto randomR = [&] {
        for (;;) {
            double v[3] = {uni(rng), uni(rng), uni(rng)};
            std::sort(v, v + 3);
            if (v[0] + v[1] + v[2] <= 1.5)
                return glm::dvec3(v[2], v[1], v[0]);
        }
    };
    auto inSupport = [](glm::dvec3 x) {
        const glm::dvec3 a = glm::abs(x);
        return a.x + a.y < 4.0 && a.x + a.z < 4.0 && a.y + a.z < 4.0;
    };

    // The offsets d (lattice points, half units) whose support meets the region: by enumeration at
    // 10^6 random points.
    std::set<std::array<int, 3>> found;
    for (int n = 0; n < 1000000; ++n) {
        const glm::dvec3 r = randomR();
        for (int x = -5; x <= 5; ++x)
            for (int y = -5; y <= 5; ++y)
                for (int z = -5; z <= 5; ++z)
                    if (((x ^ y) & 1) == 0 && ((y ^ z) & 1) == 0 && inSupport(r - glm::dvec3(x, y, z)))
                        found.insert({z, y, x});
    }
    std::vector<glm::ivec3> offsets;
    for (const auto& zyx : found) // ordered by z, then y, then x
        offsets.push_back({zyx[2], zyx[1], zyx[0]});
    if (offsets.size() != 32) {
        std::fprintf(stderr, "%zu offsets, not 32\n", offsets.size());
        return 1;
    }

    // Each term phi(r - d) is one polynomial over the whole region (one piece of phi, one signed
    // permutation): fit it and check it.
    constexpr int kFit = 600, kCheck = 300;
    std::vector<glm::dvec3> pts(kFit + kCheck);
    for (auto& r : pts)
        r = randomR();
    const glm::dvec3 ref(0.625, 0.375, 0.125); // about the region's centroid, exact in float
    std::vector<double> a(std::size_t(kFit) * kTerms);
    for (int i = 0; i < kFit; ++i)
        for (int t = 0; t < kTerms; ++t)
            a[std::size_t(i) * kTerms + t] = monomial(pts[i] - ref, order[t]);
    std::vector<std::vector<double>> coefs;
    double worstFit = 0.0, worstSum = 0.0;
    for (const glm::ivec3& d : offsets) {
        std::vector<double> b(kFit);
        for (int i = 0; i < kFit; ++i)
            b[i] = bccray::quinticBoxSpline(pts[i] - glm::dvec3(d));
        std::vector<double> c = leastSquares(a, b, kFit, kTerms);
        for (double& v : c) // what the fit leaves of a zero coefficient
            if (std::abs(v) < 1e-12)
                v = 0.0;
        for (int i = kFit; i < kFit + kCheck; ++i) {
            double p = 0.0;
            for (int t = 0; t < kTerms; ++t)
                p += c[t] * monomial(pts[i] - ref, order[t]);
            worstFit = std::max(worstFit, std::abs(p - bccray::quinticBoxSpline(pts[i] - glm::dvec3(d))));
        }
        coefs.push_back(c);
    }
    for (int i = kFit; i < kFit + kCheck; ++i) { // the terms sum to one
        double sum = 0.0;
        for (const auto& c : coefs)
            for (int t = 0; t < kTerms; ++t)
                sum += c[t] * monomial(pts[i] - ref, order[t]);
        worstSum = std::max(worstSum, std::abs(sum - 1.0));
    }
    if (worstFit > 1e-12 || worstSum > 1e-12) {
        std::fprintf(stderr, "fit residual %.3g, sum %.3g: a term is not one polynomial\n", worstFit, worstSum);
        return 1;
    }

    std::printf("// box_spline_tables.h - GENERATED by tools/box_spline_tables.cpp; do not edit.\n"
                "// The quintic 8-direction box spline's 32 terms over the wedge of the Voronoi cell (see that\n"
                "// file and recon_box.h, which evaluates them): term t is phi(r - d_t) as a polynomial of degree 5\n"
                "// in u = r - BCC_BOX_ORIGIN, fitted to the recurrence (residual %.2g; the 32 sum to one within\n"
                "// %.2g), and its gradient's exact derivative polynomials; BCC_BOX_TERMS lists the offsets d_t.\n"
                "// Coefficients are IEEE float bit patterns (BCC_K), so both languages read the same constants.\n"
                "// Data only: the polynomials depend on u alone.\n"
                "#ifndef BCCRAY_SHARED_BOX_SPLINE_TABLES_H\n#define BCCRAY_SHARED_BOX_SPLINE_TABLES_H\n\n"
                "#include \"prelude.h\"\n\n",
                worstFit, worstSum);
    std::printf("// The expansion point of the polynomials (r, half units; exact in float).\n"
                "#define BCC_BOX_ORIGIN vec3(%gf, %gf, %gf)\n\n",
                ref.x, ref.y, ref.z);
    for (std::size_t t = 0; t < offsets.size(); ++t) {
        std::printf("BCC_INLINE float boxValue%zu(vec3 u)\n{\n    precise float p = %s;\n    return p;\n}\n\n", t,
                    hornerPolynomial(coefs[t], kDegree).c_str());
        std::printf("BCC_INLINE vec3 boxGradient%zu(vec3 u)\n{\n", t);
        for (int axis = 0; axis < 3; ++axis) {
            std::vector<double> g;
            for (const auto& e : gradOrder) {
                std::array<int, 3> up = e;
                ++up[axis];
                double c = 0.0;
                for (int m = 0; m < kTerms; ++m)
                    if (order[m] == up)
                        c = coefs[t][m] * double(up[axis]);
                g.push_back(c);
            }
            std::printf("    precise float g%c = %s;\n", "xyz"[axis], hornerPolynomial(g, kDegree - 1).c_str());
        }
        std::printf("    return vec3(gx, gy, gz);\n}\n\n");
    }
    std::printf("// X(t, d_t): term t's lattice offset d_t (half units, in the wedge frame), in the order of t.\n"
                "#define BCC_BOX_TERMS(X) \\\n");
    for (std::size_t t = 0; t < offsets.size(); ++t)
        std::printf("    X(%zu, %d, %d, %d)%s\n", t, offsets[t].x, offsets[t].y, offsets[t].z,
                    t + 1 < offsets.size() ? " \\" : "");
    std::printf("\n#endif\n");
    std::fprintf(stderr, "%zu terms, fit %.3g, sum %.3g\n", offsets.size(), worstFit, worstSum);
    return 0;
}
