#!/usr/bin/env bash
# Installs the Debian packages of debian-packages.txt that are missing. A quick no-op when all are
# present; runs apt-get update once, only when something must be installed. Root, or sudo.
set -euo pipefail
list="${1:-$(dirname "$0")/../debian-packages.txt}"
[ -r "$list" ] || { echo "install_deps: cannot read package list '$list'" >&2; exit 2; }

mapfile -t wanted < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$list" | grep -v '^$')
missing=()
for p in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [ "$status" = "installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#wanted[@]} Debian packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null; then
  sudo=(sudo)
else
  echo "install_deps: ${#missing[@]} packages missing (${missing[*]}) and not root, no sudo" >&2
  exit 1
fi
echo "install_deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
