#!/usr/bin/env bash
# test_mpi: `mpirun --oversubscribe -np N bccray render --distributed` for N = 1, 2, 3, 4, 8 on
# both grids, several schemes, modes and views, against the single-process render of the same
# flags (mip and iso: the same PNG byte for byte; dvr: within the bound docs/distributed.md
# derives, 1 level, early termination included: the restart pass renders again the pixels whose
# segment holds samples the single render leaves out); then
# several blocks per rank (--blocks); failing ranks: one rank given a file it cannot open, a
# refused flag, fewer blocks than ranks - every rank ends,
# the error is one line naming the rank, the exit status is non-zero and no image is written.
#   test_mpi.sh BCCRAY_BINARY WORK_DIR [MPI_API_BINARY]  (the last: tests/mpi/mpi_api.cpp, run first)
set -euo pipefail
bccray=$1
work=$2
api=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# One thread per rank on this machine's few cores; no pipeline cache between the runs.
mpi=(mpirun --oversubscribe --bind-to none)
failures=0
dist=() # flags for the distributed runs only

check() { # name max8 ranks... -- flags...
  local name=$1 max=$2
  shift 2
  local counts=()
  while [ "$1" != "--" ]; do counts+=("$1"); shift; done
  shift
  "$bccray" render "$@" -o "$work/$name-single.png"
  for n in "${counts[@]}"; do
    rm -f "$work/$name-$n.png"
    "${mpi[@]}" -np "$n" "$bccray" render --distributed "${dist[@]}" "$@" -o "$work/$name-$n.png"
    if [ "$max" = 0 ]; then
      if cmp -s "$work/$name-single.png" "$work/$name-$n.png"; then
        echo "ok: $name, $n ranks: the same PNG"
      else
        echo "FAIL: $name, $n ranks: the PNG differs from the single render's"
        python3 "$here/png_diff.py" "$work/$name-single.png" "$work/$name-$n.png" 255 || true
        failures=$((failures + 1))
      fi
    elif out=$(python3 "$here/png_diff.py" "$work/$name-single.png" "$work/$name-$n.png" "$max"); then
      echo "ok: $name, $n ranks: $out (bound $max)"
    else
      echo "FAIL: $name, $n ranks: $out (bound $max)"
      failures=$((failures + 1))
    fi
  done
}

if [ -n "$api" ]; then
  for n in 2 5; do
    if "${mpi[@]}" -np "$n" "$api"; then
      echo "ok: the library on a split communicator, $n world ranks"
    else
      echo "FAIL: the library on a split communicator, $n world ranks"
      failures=$((failures + 1))
    fi
  done
fi

cpu=(--backend cpu --threads 1 --size 96x80 --res 28)
check bcc-sheared-dvr 1 1 2 3 4 8 -- "${cpu[@]}"
dist=(--composite gather)
check bcc-sheared-dvr-gather 1 3 -- "${cpu[@]}" --ert 0.95
# Several blocks per rank (--blocks): each rank renders a run of neighbouring blocks.
dist=(--blocks 5)
check bcc-sheared-dvr-5-blocks 1 1 2 -- "${cpu[@]}" --ert 0.95
check cc-trilinear-mip-5-blocks 0 3 -- "${cpu[@]}" --grid cc --mode mip --azimuth 70 --elevation -20
dist=(--blocks 7 --composite gather)
check bcc-boxqi-iso-7-blocks 0 3 -- "${cpu[@]}" --interp box-spline-qi --mode iso --iso 0.45
dist=()
check bcc-sheared-dvr-noert 1 2 5 -- "${cpu[@]}" --ert 1
check cc-trilinear-mip 0 1 2 3 4 8 -- "${cpu[@]}" --grid cc --mode mip --azimuth 70 --elevation -20
check bcc-boxqi-iso 0 2 3 8 -- "${cpu[@]}" --interp box-spline-qi --mode iso --iso 0.45
check cc-catmullrom-iso-inside 0 4 -- "${cpu[@]}" --grid cc --interp catmull-rom --mode iso --iso 0.5 \
  --eye 0.1,-0.2,0.05 --center 0.4,1,0.3 --fov 70
check bcc-bilinear-mip 0 3 -- "${cpu[@]}" --interp bilinear --mode mip
# Both backends: each rank its own lavapipe device.
check vulkan-bcc-dvr-lattice 1 2 4 -- --size 96x80 --res 28 --gradients lattice --validate
check vulkan-cc-iso 0 3 -- --size 96x80 --res 28 --grid cc --mode iso --iso 0.5 --validate

# A raw file: every rank reads its rows only.
python3 - "$work/ramp.raw" <<'PY'
import sys
n = (30, 26, 22)
with open(sys.argv[1], 'wb') as f:
    f.write(bytes((x * 7 + y * 3 + z * 5) % 251 for z in range(n[2]) for y in range(n[1]) for x in range(n[0])))
PY
raw=(--volume "$work/ramp.raw" --raw-dims 30,26,22 --raw-type uint8 --backend cpu --threads 1 --size 64x64)
check raw-mip 0 1 3 4 -- "${raw[@]}" --mode mip

# NRRD: a BCC gzip file (written by bccray resample), read in parts; a CC file resampled to BCC
# block by block (the B-spline prefilter's margin: within 1 level), and by Catmull-Rom (local: the same).
"$bccray" resample --res 30 -o "$work/ml30-bcc.nrrd"
nrrd=(--backend cpu --threads 1 --size 80x72)
check nrrd-bcc-gzip-mip 0 2 4 -- "${nrrd[@]}" --volume "$work/ml30-bcc.nrrd" --mode mip
check nrrd-bcc-gzip-dvr 1 3 -- "${nrrd[@]}" --volume "$work/ml30-bcc.nrrd"
python3 - "$work/ramp.raw" "$work/ramp.nrrd" <<'PY'
import gzip, sys
data = open(sys.argv[1], 'rb').read()
header = 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 30 26 22\nspacings: 1 1 1.5\nencoding: gzip\n\n'
open(sys.argv[2], 'wb').write(header.encode() + gzip.compress(data))
PY
check nrrd-cc-to-bcc-mip 1 3 -- "${nrrd[@]}" --volume "$work/ramp.nrrd" --grid bcc --mode mip
check nrrd-cc-to-bcc-catmull-rom-mip 0 4 -- "${nrrd[@]}" --volume "$work/ramp.nrrd" --grid bcc --filter catmull-rom --mode mip

# Failing ranks: rank 2 of 3 cannot open its file (MPMD: the same command but for the path).
fail_case() { # name expected-text mpirun-args...
  local name=$1 want=$2
  shift 2
  rm -f "$work/$name.png"
  set +e
  err=$(timeout 120 "${mpi[@]}" "$@" 2>&1 >/dev/null)
  rc=$?
  set -e
  # One distinct line (a flag refused before MPI starts is refused alike by every rank).
  lines=$(printf '%s\n' "$err" | grep 'bccray: ' | sort -u | grep -c . || true)
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] && [ "$lines" -eq 1 ] && printf '%s' "$err" | grep -q -- "$want" &&
    [ ! -e "$work/$name.png" ]; then
    echo "ok: $name: exit $rc, one line: $(printf '%s\n' "$err" | grep 'bccray: ' | sort -u)"
  else
    echo "FAIL: $name: exit $rc (124: it hung), $lines error lines, image $( [ -e "$work/$name.png" ] && echo written || echo absent):"
    printf '%s\n' "$err"
    failures=$((failures + 1))
  fi
}
flags=(render --distributed --raw-dims 30,26,22 --raw-type uint8 --backend cpu --size 64x64)
fail_case missing-file "rank 2: .*missing.raw" \
  -np 2 "$bccray" "${flags[@]}" --volume "$work/ramp.raw" -o "$work/missing-file.png" : \
  -np 1 "$bccray" "${flags[@]}" --volume "$work/missing.raw" -o "$work/missing-file.png"
fail_case bad-flag "composite" -np 2 "$bccray" render --distributed --composite nonsense -o "$work/bad-flag.png"
fail_case too-few-blocks "fewer blocks than the 3 ranks" -np 3 "$bccray" render --distributed --blocks 2 \
  --backend cpu --size 32x32 --res 16 -o "$work/too-few-blocks.png"

if [ "$failures" -ne 0 ]; then
  echo "test_mpi: $failures failed"
  exit 1
fi
echo "test_mpi: all passed"
