#!/usr/bin/env bash
# Idempotent install of every system package Sightline needs (Debian 12).
# Safe to run repeatedly: packages already present are skipped by apt.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git bzip2
  clang-format
  libeigen3-dev libqhull-dev libpcl-dev libnanoflann-dev
  libboost-dev nlohmann-json3-dev libsqlite3-dev sqlite3 libssl-dev
  cyclonedds-dev cyclonedds-tools
  liboctomap-dev libembree-dev libassimp-dev
  libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  chromium
)
# The dashboard (web/: three.js) and its browser tests (playwright-core
# driving Debian's chromium; no browser download) need Node.js and npm;
# Debian's when the machine has none of its own.
if ! command -v npm >/dev/null 2>&1; then packages+=(nodejs npm); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# playwright-core (the browser test) needs Node.js 20 or newer; Debian 12's
# own is 18. The dashboard itself (three.js, served as files) needs none.
node_major=$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)
if [ "$node_major" -lt 20 ]; then
  echo "install-deps: warning: Node.js $node_major is too old for the browser test" \
    "(Dashboard.InChromium needs 20 or newer, e.g. NodeSource's nodejs)" >&2
fi

# The web packages, exactly as web/package-lock.json pins them; again only
# when the lock changed since the last install.
web="$(dirname "$0")/../web"
if [ ! -f "$web/node_modules/.package-lock.json" ] ||
  [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; then
  echo "install-deps: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund)
else
  echo "install-deps: web packages present"
fi
