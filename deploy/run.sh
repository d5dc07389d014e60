#!/usr/bin/env bash
# The README's main-job command. Until the simulated mission exists (issue 7),
# the main job is the frontier pipeline on the real laser scan shipped in
# tests/data: it installs, builds, runs sightline-frontiers and writes the
# visible mesh (PLY) and the frontiers (JSON) to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc 2>/dev/null || echo 2)" --target sightline-frontiers
mkdir -p out
./build/tools/sightline-frontiers \
  --cloud tests/data/octomap_scan.dat.bz2 --viewpoint 0,0,0 \
  --config deploy/config/frontiers-halfspace-scan.json \
  --json out/octomap_scan_frontiers.json --mesh out/octomap_scan_mesh.ply "$@"
echo "wrote out/octomap_scan_frontiers.json and out/octomap_scan_mesh.ply"
