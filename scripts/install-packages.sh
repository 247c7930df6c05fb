#!/usr/bin/env bash
# Installs those of the given Debian packages that are not installed yet
# (apt-get update first, sudo when not root); does nothing when all are.
# Usage: scripts/install-packages.sh CALLER PACKAGE...
#   CALLER names the script in the messages, e.g. "setup".
set -euo pipefail

if (($# < 2)); then
  echo "usage: scripts/install-packages.sh CALLER PACKAGE..." >&2
  exit 2
fi
caller=$1
shift
missing=()
for p in "$@"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
((${#missing[@]})) || exit 0
echo "$caller: installing missing Debian packages: ${missing[*]}"
SUDO=""
[[ $(id -u) -ne 0 ]] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq || echo "$caller: apt-get update failed; trying the local package lists"
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
