#!/usr/bin/env bash
# Checks that debian-packages.txt is complete: makes a minimal Debian 12 root with debootstrap
# (none of the packages installed), clones the committed HEAD into it and runs `make test` there,
# timing the whole cold run. Needs root and the Debian mirror; takes 15 to 30 minutes.
#   usage: bash scripts/cold_check.sh [ROOT_DIR] [MAKE_TARGET]   (default /tmp/pp_cold, test)
set -euo pipefail
root=${1:-/tmp/pp_cold}
target=${2:-test}
repo=$(cd "$(dirname "$0")/.." && pwd)
[ "$(id -u)" -eq 0 ] || { echo "cold_check: must run as root (debootstrap, chroot)" >&2; exit 1; }
command -v debootstrap >/dev/null || apt-get install -y -q debootstrap

start=$(date +%s)
if [ ! -x "$root/usr/bin/apt-get" ]; then
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian
fi
cp /etc/resolv.conf /etc/hosts "$root/etc/"
for fs in proc sys dev dev/pts; do mountpoint -q "$root/$fs" || mount --bind "/$fs" "$root/$fs"; done
trap 'for fs in dev/pts dev sys proc; do umount -l "$root/$fs" 2>/dev/null || true; done' EXIT

rm -rf "$root/work/planetary_perception"
mkdir -p "$root/work"
git clone -q "$repo" "$root/work/planetary_perception"
[ -d "$repo/../shared" ] && { rm -rf "$root/work/shared"; cp -r "$repo/../shared" "$root/work/shared"; }
boot=$(date +%s)
# A fresh Debian 12 machine has make; minbase does not.
chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 \
  bash -c "apt-get update -q >/dev/null && apt-get install -y -q make git >/dev/null && cd /work/planetary_perception && time make $target"
end=$(date +%s)
echo "cold_check: debootstrap $((boot - start)) s, make $target $((end - boot)) s (packages, build and tests)"
