#!/usr/bin/env bash
# Installs bccray's build, run and test dependencies from Debian 12 packages (run as root).
# Only missing packages are fetched, so a machine that has them all needs no network.
set -euo pipefail
packages=(
  cmake g++ make                       # toolchain
  libvulkan-dev                        # Vulkan loader and headers
  mesa-vulkan-drivers                  # lavapipe, the CPU Vulkan driver
  vulkan-validationlayers              # VK_LAYER_KHRONOS_validation (tests, --validate)
  glslang-tools spirv-tools            # glslangValidator (GLSL -> SPIR-V), spirv-opt: at build time
  libglm-dev libstb-dev                # vector maths, PNG writer
  nlohmann-json3-dev libcli11-dev      # JSON (transfer functions, --stats), command line
  libteem-dev libnifti2-dev zlib1g-dev # volume files: NRRD, NIfTI, gzip
  libbz2-dev                           # bzip2 NRRD data
  doctest-dev                          # tests
  mricron-data                         # tests: the ch2.nii.gz template
  gnuplot-nox                          # bccray bench: time_vs_error.png
  python3                              # tools/compare_builds.py
  python3-vtk9 xvfb xauth              # tools/peer_vtk.py: VTK 9.1's ray casters, an X server for them
  clang libclang-rt-14-dev             # tools/fuzz.sh: libFuzzer, clang's ASan and UBSan runtimes
  libglfw3-dev libimgui-dev            # bccray view: the window, the panel (ImGui's GLFW and Vulkan backends)
  libopenmpi-dev openmpi-bin           # bccray render --distributed: MPI (mpirun, the C bindings)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
