#!/bin/sh
# Install what is missing, build, and run the default scene: seed case 3.2, the bar
# on a rigid wall, thermo-mechanically (plastic heating, conduction, softening).
# Prints where the ParaView files are.
set -e
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
./build/app/thermosph run cases/bar_wall_thermal.toml --out runs/bar_wall_thermal
