#!/usr/bin/env bash
# Peer comparison on workload W (see benches/peers.py). Builds, when missing:
#  - a local Python virtual environment with NumPy and SciPy from PyPI (benches/.venv);
#  - the SUNDIALS CVODE harness benches/cvode_w.c, linked statically against Debian's
#    libsundials-dev (installed with apt-get when its headers are absent; if its dependencies
#    cannot be installed, the package is downloaded and unpacked into benches/.sundials);
#  - the diffsol harness benches/diffsol_w (a cargo project of its own, not in the workspace);
#  - jounce's workload example.
# Then prints the ratios measured side by side in one run.
# Usage: bash benches/peers.sh [repeats]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=benches/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --upgrade pip
  "$venv/bin/pip" install --quiet numpy scipy
fi
"$venv/bin/python" -c "import scipy, numpy; print('scipy', scipy.__version__, 'numpy', numpy.__version__)"

sundials_inc=/usr/include
sundials_lib=/usr/lib/x86_64-linux-gnu
if [ ! -f "$sundials_inc/cvode/cvode.h" ] || [ ! -f "$sundials_lib/libsundials_cvode.a" ]; then
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -q libsundials-dev >/dev/null 2>&1; then
    local_root=benches/.sundials
    if [ ! -f "$local_root/usr/include/cvode/cvode.h" ]; then
      tmp=$(mktemp -d)
      (cd "$tmp" && apt-get download libsundials-dev >/dev/null 2>&1)
      mkdir -p "$local_root"
      dpkg -x "$tmp"/libsundials-dev_*.deb "$local_root"
      rm -rf "$tmp"
    fi
    sundials_inc=$local_root/usr/include
    sundials_lib=$local_root/usr/lib/x86_64-linux-gnu
  fi
fi
mkdir -p target
cc -O2 -I"$sundials_inc" benches/cvode_w.c \
  "$sundials_lib/libsundials_cvode.a" "$sundials_lib/libsundials_nvecserial.a" -lm \
  -o target/cvode_w

cargo build --release --quiet --manifest-path benches/diffsol_w/Cargo.toml
cargo build --release --example workload_w
"$venv/bin/python" benches/peers.py "${1:-5}"
