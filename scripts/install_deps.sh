#!/bin/sh
# Install the Debian 12 packages thermosph builds and tests with (run as root).
set -e
PKGS="cmake ninja-build g++ libeigen3-dev libsundials-dev libsuitesparse-dev libvtk9-dev libgtest-dev \
libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libbenchmark-dev libopenblas-dev libhypre-dev libopenmpi-dev \
python3 python3-matplotlib"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "installing:$missing"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq $missing
fi
