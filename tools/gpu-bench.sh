#!/usr/bin/env bash
# gpu-bench.sh [OUT] - bccray on a real GPU: builds, checks that a hardware Vulkan device is there,
# and writes OUT (default docs/bench/gpu/<device>) with
#  - device.txt: the device bccray picks (name, driver, API version);
#  - frames.md / frames.json: frames per second at 512x512 for ML on CC and BCC at N = 64, 128 and
#    256 (the "256^3-equivalent BCC volume" of issue 18: --res 256 --grid bcc), every linear scheme,
#    unshaded, shaded and shaded with --gradients lattice (render --repeat 20 medians, GPU
#    timestamps), CC trilinear and BCC sheared also with --fetch hardware (the device's linear
#    filtering), and the ratio of the two;
#  - filtered-bound.txt: tests/test_filtered on that device (hardware filtering against its
#    derived error bound, docs/design.md#hardware-filtering), with the largest differences found;
#  - bench/: `bccray bench --quick` on that device (run time against error), and bench-hardware/:
#    the same with --fetch hardware (CC trilinear and BCC sheared filtered by the device);
#  - peer/: tools/peer_vtk.py (VTK's CPU and, on a GPU, its GPU raycaster) where python3-vtk9 is
#    installed.
# Run it as root on a machine with a GPU (the Vulkan loader finds its ICD); nothing here needs a
# display. Commit OUT afterwards.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target bccray test_filtered >/dev/null
B=build/bccray
probe=$($B render --synth ml --res 16 --size 16x16 --stats -o /tmp/bccray-gpu-probe.png)
device=$(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["device"])' "$probe")
case "$device" in
  *llvmpipe*|*lavapipe*|*SwiftShader*)
    echo "gpu-bench: the Vulkan device is $device (a CPU driver): no GPU to measure" >&2
    exit 1 ;;
esac
slug=$(echo "$device" | tr -c 'A-Za-z0-9\n' '-' | tr -s '-' | sed 's/-$//')
out=${1:-docs/bench/gpu/$slug}
mkdir -p "$out"
echo "$probe" >"$out/device.txt"
command -v vulkaninfo >/dev/null && vulkaninfo --summary >>"$out/device.txt" 2>/dev/null || true
python3 - "$B" "$out" <<'PY'
import json, subprocess, sys
B, out = sys.argv[1], sys.argv[2]
rows = []
for grid, schemes in (("cc", ["trilinear"]), ("bcc", ["sheared", "barycentric", "trilinear"])):
    for res in (64, 128, 256):
        for interp in schemes:
            fetches = ["auto", "hardware"] if interp in ("trilinear", "sheared") and (grid, interp) != ("bcc", "trilinear") else ["auto"]
            for shading in (["--shading", "none"], ["--shading", "phong"], ["--shading", "phong", "--gradients", "lattice"]):
                for fetch in fetches:
                    cmd = [B, "render", "--synth", "ml", "--res", str(res), "--grid", grid, "--interp", interp,
                           "--size", "512x512", "--repeat", "20", "--fetch", fetch, "--stats",
                           "-o", "/tmp/bccray-gpu.png"] + shading
                    r = subprocess.run(cmd, capture_output=True, text=True)
                    if r.returncode != 0:
                        print("gpu-bench: failed:", " ".join(cmd), r.stderr.strip(), file=sys.stderr)
                        continue
                    j = json.loads(r.stdout.strip().splitlines()[-1])
                    name = " ".join(shading[1:]).replace("--gradients ", "")
                    rows.append({"grid": grid, "res": res, "interp": interp, "shading": name, "fetch": j["fetch"],
                                 "samples": j["lattice_samples"], "render_ms": j["render_ms"],
                                 "fps": 1000.0 / j["render_ms"] if j["render_ms"] > 0 else None,
                                 "timer": j["render_timer"]})
                    print(grid, res, interp, name, j["fetch"], "%.3f ms" % j["render_ms"], flush=True)
json.dump(rows, open(f"{out}/frames.json", "w"), indent=1)
exact = {(r["grid"], r["res"], r["interp"], r["shading"]): r["render_ms"] for r in rows if r["fetch"] != "hardware"}
with open(f"{out}/frames.md", "w") as f:
    f.write("| grid | N | scheme | shading | fetch | lattice samples | render ms (median of 20) | frames/s | x exact |\n|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        base = exact.get((r["grid"], r["res"], r["interp"], r["shading"]))
        ratio = f"{r['render_ms'] / base:.2f}" if r["fetch"] == "hardware" and base else ""
        f.write(f"| {r['grid']} | {r['res']} | {r['interp']} | {r['shading']} | {r['fetch']} | {r['samples']} | {r['render_ms']:.3f} | {r['fps']:.0f} | {ratio} |\n")
PY
build/tests/test_filtered --success=false >"$out/filtered-bound.txt" 2>&1 || echo "gpu-bench: hardware filtering left its bound (filtered-bound.txt)" >&2
$B bench --quick --out "$out/bench" >/dev/null
$B bench --quick --fetch hardware --out "$out/bench-hardware" >/dev/null
if python3 -c 'import vtk' 2>/dev/null && [ -x tools/peer_vtk.py ]; then
  xvfb-run -a python3 tools/peer_vtk.py --bccray "$B" --out "$out/peer" || echo "gpu-bench: peer comparison failed" >&2
fi
echo "gpu-bench: results in $out"
