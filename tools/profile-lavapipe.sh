#!/usr/bin/env bash
# profile-lavapipe.sh OUTDIR BCCRAY render-flags... - where a render's time goes on lavapipe.
#
# Runs `BCCRAY render FLAGS --repeat 400` (long enough to sample), records the CPU for 6 s with
# `perf record -e cpu-clock` (a software clock: works where hardware counters do not), dumps the JIT
# code of the hottest mapping from the running process with gdb, disassembles it (objdump), and
# writes OUTDIR/profile.txt: each instruction with its share of the samples, hottest first, and the
# shares of the indirect-call targets (lavapipe's texel-fetch functions). Needs perf (linux-perf),
# gdb and binutils, and permission to attach to a process (root in CI-like machines).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: tools/profile-lavapipe.sh OUTDIR BCCRAY [render flags...]" >&2
  exit 2
fi
out=$1; bin=$2; shift 2
for t in perf gdb objdump python3; do
  command -v "$t" >/dev/null || { echo "profile-lavapipe: $t not found" >&2; exit 1; }
done
mkdir -p "$out"
"$bin" render "$@" --repeat 400 -o "$out/render.png" >/dev/null 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
sleep 6 # pipeline compiled, renders running
perf record -e cpu-clock -F 4000 -p "$pid" -o "$out/perf.data" -- sleep 6 >/dev/null 2>&1
# User-space addresses only (the kernel's, ffff..., are in no mapping of the process).
perf script -i "$out/perf.data" -F ip 2>/dev/null | grep -v "^ *ffff" | sort | uniq -c | sort -rn >"$out/ips.txt"
top=$(head -1 "$out/ips.txt" | awk '{print $2}')
# The mapping that holds the hottest address, and every other executable mapping of its size:
# lavapipe may JIT the same shader several times (identical code), whose samples are folded onto
# the first copy by their offset.
python3 - "$top" "$pid" "$out" <<'PY'
import sys
t, pid, out = int(sys.argv[1], 16), sys.argv[2], sys.argv[3]
maps = []
for line in open(f"/proc/{pid}/maps"):
    f = line.split()
    a, b = (int(x, 16) for x in f[0].split("-"))
    if "x" in f[1]:
        maps.append((a, b))
hot = next((m for m in maps if m[0] <= t < m[1]), None)
if hot is None:
    sys.exit("profile-lavapipe: the hottest address is in no executable mapping")
size = hot[1] - hot[0]
copies = [m for m in maps if m[1] - m[0] == size]
with open(f"{out}/range.txt", "w") as f:
    f.write(f"0x{hot[0]:x} 0x{hot[1]:x}\n")
    for a, _ in copies:
        f.write(f"copy 0x{a:x}\n")
PY
read -r lo hi < "$out/range.txt"
gdb -p "$pid" -batch -ex "dump binary memory $out/jit.bin $lo $hi" >/dev/null 2>&1
kill "$pid" 2>/dev/null || true
objdump -D -b binary -mi386:x86-64 --adjust-vma="$lo" "$out/jit.bin" >"$out/jit.asm"
python3 - "$out" <<'PY'
import re, sys
out = sys.argv[1]
lines = open(f"{out}/range.txt").read().split("\n")
base = int(lines[0].split()[0], 16)
size = int(lines[0].split()[1], 16) - base
copies = [int(l.split()[1], 16) for l in lines[1:] if l.startswith("copy")]
count, total = {}, 0
for line in open(f"{out}/ips.txt"):
    c, a = line.split()
    a = int(a, 16)
    for start in copies: # fold the identical copies onto the dumped one
        if start <= a < start + size:
            a = base + (a - start)
            break
    count[a] = count.get(a, 0) + int(c)
    total += int(c)
ins = []
for line in open(f"{out}/jit.asm"):
    m = re.match(r"\s*([0-9a-f]+):\s*(.*)", line)
    if m:
        ins.append((int(m.group(1), 16), m.group(2).split("\t")[-1]))
inside = sum(count.get(a, 0) for a, _ in ins)
# Functions: the JIT code's ret-terminated blocks; the shader's body is the first and largest.
starts = [ins[0][0]] + [ins[i + 1][0] for i, (a, t) in enumerate(ins[:-1]) if t.startswith("ret")]
with open(f"{out}/profile.txt", "w") as f:
    f.write(f"samples {total}, {100 * inside / total:.1f}% in the dumped JIT code ({len(copies)} identical copies folded)\n\nblocks (ret to ret):\n")
    for i, s in enumerate(starts):
        e = starts[i + 1] if i + 1 < len(starts) else ins[-1][0] + 1
        share = sum(c for a, c in count.items() if s <= a < e)
        if share > 0.005 * total:
            f.write(f"  {s:x}-{e:x} {100 * share / total:5.1f}%\n")
    f.write("\nhottest instructions:\n")
    for a, t in sorted(ins, key=lambda x: -count.get(x[0], 0))[:60]:
        f.write(f"  {100 * count.get(a, 0) / total:5.2f}% {a:x} {t}\n")
print(f"{out}/profile.txt")
PY
