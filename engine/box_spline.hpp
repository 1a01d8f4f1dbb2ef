// box_spline.hpp - the BCC box splines from their definition (slow; for the table generator,
// tools/box_spline_tables.cpp, and the tests, never for rendering).
//
// Directions, in BCC half-unit lattice coordinates (shaders/shared/lattice.h, h = a/2): the four
// nearest-neighbour directions xi_0 = (-1,1,1), xi_1 = (1,-1,1), xi_2 = (1,1,-1), xi_3 = (1,1,1);
// any three have |det| = 4 and generate the lattice. A box spline M_Xi on a multiset Xi of them
// (multiplicity m_i of xi_i) is evaluated by de Boor's recurrence: for x = sum t_xi xi,
//   (n - 3) M_Xi(x) = sum_xi t_xi M_{Xi\xi}(x) + (1 - t_xi) M_{Xi\xi}(x - xi),
// with the t of three distinct directions from solving x = sum t_b b and zero for the rest (copies
// of one direction share its t), down to three distinct directions, where M is 1/|det| on the
// half-open parallelepiped [0,1)^3 spanned by them and 0 elsewhere; fewer than three distinct
// directions do not span space and give 0. M_Xi integrates to 1, so on the lattice (one point per
// 4 h^3) the shifts sum to 1/4.
#pragma once

#include <array>

#include <glm/glm.hpp>

namespace bccray {

// M_Xi(x), not centred (support sum_i m_i [0,1] xi_i). Exact up to double rounding at points off
// its knot planes; on them the half-open base case picks one side.
double boxSplineByRecurrence(const std::array<int, 4>& multiplicity, glm::dvec3 x);

// The quintic 8-direction box spline (each direction twice; C^2, degree 5), centred on the origin
// and scaled so that its lattice shifts sum to one: phi(x) = 4 M(x + (2,2,2)). Support: the
// rhombic dodecahedron |x_i| + |x_j| < 4 (h units), which holds 32 lattice points around any
// point. phi(0) = 2/5. Symmetric under every permutation and sign change of the axes.
double quinticBoxSpline(glm::dvec3 x);

// Its gradient from the definition: the derivative along a direction is a difference of box
// splines with that direction removed, D_xi M_Xi = M_{Xi\xi} - M_{Xi\xi}(. - xi); the gradient
// solves the three directional derivatives along xi_0, xi_1, xi_2.
glm::dvec3 quinticBoxSplineGradient(glm::dvec3 x);

} // namespace bccray
