#!/usr/bin/env bash
# Distributed rendering on one machine (docs/distributed.md): for each rank count and compositing
# method, `mpirun -np N bccray render --distributed --stats` REPEATS times; the medians of the
# slowest rank's render, the compositing (from the barrier after the renders to the image at rank
# 0; with early termination it includes the restart pass), the time in MPI calls, the bytes the
# ranks sent, and the pixels the restart pass rendered again. On a machine with fewer cores than
# ranks the render times are oversubscribed (they say nothing of scaling); compositing and bytes
# are what a cluster's model needs (docs/distributed.md: the scaling model).
#   tools/bench-distributed.sh [BCCRAY] [OUT.md] [REPEATS]  (default build/bccray, stdout, 3)
set -euo pipefail
bccray=${1:-build/bccray}
out=${2:-/dev/stdout}
repeats=${3:-3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scene=(--res 64 --backend cpu --threads 1)
{
  echo "| ranks | composite | image | render ms (slowest rank) | composite ms | in MPI ms | restart ms (slowest rank) | pixels rendered again | MB sent (all ranks) | stored samples / lattice |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  for n in 1 2 4 8; do
    for method in direct-send gather; do
      for size in 512x512 1024x1024; do
        : > "$tmp/stats"
        for _ in $(seq "$repeats"); do
          mpirun --oversubscribe --bind-to none -np "$n" "$bccray" render --distributed "${scene[@]}" --size "$size" \
            --composite "$method" --stats -o "$tmp/img.png" 2>/dev/null >> "$tmp/stats"
        done
        python3 - "$tmp/stats" "$n" "$method" "$size" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
med = lambda k: statistics.median(r[k] for r in rows)
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {med('render_ms'):.1f} | {med('composite_ms'):.2f} | "
      f"{med('exchange_ms'):.2f} | {statistics.median(max(p['restart_ms'] for p in r['per_rank']) for r in rows):.1f} | "
      f"{med('restarted_pixels'):.0f} | {med('bytes_exchanged') / 1e6:.2f} | "
      f"{rows[0]['stored_samples'] / rows[0]['lattice_samples']:.2f} |")
PY
      done
    done
  done
} > "$out"
