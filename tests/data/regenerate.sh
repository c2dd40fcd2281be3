#!/bin/sh
# Regenerate the regression reference from the current build (after an intended change).
set -e
cd "$(dirname "$0")/../.."
./build/app/thermosph run cases/bar_wall_ul.toml --out /tmp/thermosph_ref -q \
  --set sph.resolution=0.5 --set scene.end_time=10e-6 --set output.vtk=false
/usr/bin/python3 -c "import json; s = json.load(open('/tmp/thermosph_ref/summary.json')); json.dump({'bodies': s['bodies'], 'particles': s['particles'], 'steps': s['steps']}, open('tests/data/bar_wall_r05_10us.json', 'w'), indent=2)"
