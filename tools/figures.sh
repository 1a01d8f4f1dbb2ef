#!/usr/bin/env bash
# Renders the figures of README.md and docs/schemes.md#images: every scheme on Marschner-Lobb
# N = 40 (the classic 41^3 volume) at 256x256, on each grid (the paper's Figure 7 as a grid of
# images), the higher-order schemes at N = 40 and 64, and the sheared scheme with the right and two
# forced wrong shear frames (the paper's Figure 8, ML 70^3 as there).
# Usage: tools/figures.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
build=${1:-build}
out=${2:-docs/images/schemes}
mkdir -p "$out"
render() { "$build/bccray" render "$@" 2>/dev/null; }
for interp in nearest trilinear bilinear bilinear-mid; do
  render --grid cc --interp "$interp" --res 40 --size 256x256 -o "$out/ml40_cc_${interp}.png"
done
for interp in nearest bilinear bilinear-mid trilinear barycentric sheared; do
  render --grid bcc --interp "$interp" --res 40 --size 256x256 -o "$out/ml40_bcc_${interp}.png"
done
# The higher-order schemes (docs/schemes.md#higher-order-schemes), N = 40 and 64.
for n in 40 64; do
  for interp in trilinear catmull-rom bspline; do
    render --grid cc --interp "$interp" --res "$n" --size 256x256 -o "$out/ml${n}_cc_${interp}.png"
  done
  for interp in barycentric radial-bspline box-spline-qi box-spline; do
    render --grid bcc --interp "$interp" --res "$n" --size 256x256 -o "$out/ml${n}_bcc_${interp}.png"
  done
done
# Figure 8: seen from azimuth 30, elevation 60 the view picks stack axis z with signs ++ (the view
# runs along (-0.43, -0.25, -0.87)); forcing x, or z with the opposite orientation, shears the
# cells across the rays.
common="--grid bcc --interp sheared --res 70 --size 256x256 --elevation 60"
"$build/bccray" render $common -o "$out/ml70_sheared_view.png"
"$build/bccray" render $common --shear-axis x -o "$out/ml70_sheared_axis_x.png"
"$build/bccray" render $common --shear-sign -- -o "$out/ml70_sheared_sign_flipped.png"
