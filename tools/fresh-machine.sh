#!/usr/bin/env bash
# fresh-machine.sh [--bare] [DIR] - times the README's first command on a fresh Debian 12 system:
# a debootstrap chroot (minbase bookworm) in DIR (default /tmp/bccray-fresh: a new directory, or
# one this script made, which it removes first), into which a clean clone of this repository's
# HEAD goes. Then, inside the chroot, it times each part of
#   tools/install-deps.sh && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release &&
#   cmake --build build -j2 && build/bccray render -o bccray.png --stats
# and prints one line per part and the total. Before the timed command the chroot gets what the
# project's machines come with (g++, cmake, make, git), unless --bare (then install-deps.sh
# installs the toolchain too, inside the time).
# Needs root, debootstrap and network access to deb.debian.org; shares the host's cores (run it on
# an otherwise idle machine). DIR stays afterwards, unmounted (rm -rf --one-file-system DIR, or
# the next run, removes it). docs/building.md#build-times has the figures.
set -euo pipefail
bare=0
if [ "${1:-}" = "--bare" ]; then
  bare=1
  shift
fi
dir=$(realpath -m "${1:-/tmp/bccray-fresh}")
root=$dir/root
repo=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel)
[ "$(id -u)" -eq 0 ] || { echo "fresh-machine: run as root (debootstrap, chroot)" >&2; exit 2; }
command -v debootstrap >/dev/null || { echo "fresh-machine: debootstrap not found (apt-get install debootstrap)" >&2; exit 2; }

cleanup() {
  for m in proc sys dev; do
    mountpoint -q "$root/$m" && umount -R "$root/$m" || true
  done
}
trap cleanup EXIT
# DIR is removed first only if this script made it (its marker file), never anything else.
if [ -e "$dir" ] && [ ! -f "$dir/.bccray-fresh" ]; then
  echo "fresh-machine: $dir exists and was not made by fresh-machine.sh: give a new directory" >&2
  exit 2
fi
cleanup
# Nothing of the host may stay mounted in the chroot when it goes (its /dev is bound there).
if grep -q " $root/" /proc/mounts; then
  echo "fresh-machine: $root still has mounts (see /proc/mounts): unmount them first" >&2
  exit 1
fi
rm -rf --one-file-system "$dir"
mkdir -p "$dir"
touch "$dir/.bccray-fresh"
echo "fresh-machine: debootstrap bookworm into $root"
debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian >"$dir/debootstrap.log" 2>&1
# The same sources as a Debian 12 machine: main, updates and security.
rm -f "$root/etc/apt/sources.list"
cat >"$root/etc/apt/sources.list.d/debian.sources" <<'EOF'
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
cp /etc/resolv.conf "$root/etc/resolv.conf"
mount -t proc proc "$root/proc"
mount --rbind /sys "$root/sys"
mount --rbind /dev "$root/dev"
if [ $bare -eq 0 ]; then
  echo "fresh-machine: the machine's own toolchain (g++, cmake, make, git), not timed"
  chroot "$root" env DEBIAN_FRONTEND=noninteractive bash -c \
    'apt-get update -qq && apt-get install -y -qq --no-install-recommends g++ cmake make git ca-certificates' \
    >"$dir/toolchain.log" 2>&1
fi
git clone -q "$repo" "$root/src"
echo "fresh-machine: the README's first command on $(git -C "$root/src" log -1 --format='%h %s' | cut -c1-60)"
# Each part timed inside the chroot with bash's own clock (minbase has no bc or time).
chroot "$root" env HOME=/root bash -c '
  set -e
  cd /src
  part() {
    local name=$1; shift
    local t0=$EPOCHREALTIME
    "$@" >"/tmp/$name.log" 2>&1 || { echo "fresh-machine: $name failed (see /tmp/$name.log in the chroot)" >&2; exit 1; }
    local t1=$EPOCHREALTIME
    echo "$name $t0 $t1"
  }
  part deps tools/install-deps.sh
  part configure cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
  part build cmake --build build -j2
  part render build/bccray render -o bccray.png --stats
' >"$dir/parts.txt"
awk '{ d = $3 - $2; total += d; printf "%-10s %7.1f s\n", $1, d } END { printf "%-10s %7.1f s = %.1f min\n", "total", total, total / 60 }' "$dir/parts.txt"
[ -s "$root/src/bccray.png" ] || { echo "fresh-machine: no bccray.png was written" >&2; exit 1; }
