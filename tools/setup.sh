#!/usr/bin/env bash
# Idempotent set-up: Debian packages, the .venv with the host package, PlatformIO's offline core.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"

want=$(grep -v '^\s*#' tools/apt-packages.txt | awk 'NF')
missing=""
for p in $want; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "setup: installing Debian packages:$missing"
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q $missing
fi

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
stamp=.venv/.setup-stamp
if [ ! -f "$stamp" ] || [ host/pyproject.toml -nt "$stamp" ] || [ tools/requirements-dev.txt -nt "$stamp" ] || [ tools/constraints.txt -nt "$stamp" ]; then
  .venv/bin/pip install -q --upgrade pip
  .venv/bin/pip install -q -e "host[dev]" -r tools/requirements-dev.txt -c tools/constraints.txt
  touch "$stamp"
fi

if [ -x tools/pio_setup.sh ]; then
  tools/pio_setup.sh
fi
echo "setup: ok"
