#!/usr/bin/env bash
# Install the Debian packages given as arguments that are not installed yet.
# Fast when nothing is missing (one dpkg-query call); runs apt-get update only
# when something has to be installed.
set -euo pipefail
[ $# -gt 0 ] || exit 0
missing=()
status=$(dpkg-query -W -f='${Package} ${db:Status-Abbrev}\n' "$@" 2>/dev/null || true)
for p in "$@"; do
    if ! grep -q "^${p} ii" <<<"$status"; then
        missing+=("$p")
    fi
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "deps: installing missing Debian packages: ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
        echo "deps: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
log=$(mktemp)
if ! { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >"$log" 2>&1; then
    tail -n 30 "$log" >&2
    rm -f "$log"
    echo "deps: apt-get failed for: ${missing[*]}" >&2
    exit 1
fi
rm -f "$log"
echo "deps: installed ${#missing[@]} package(s)" >&2
