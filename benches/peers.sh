#!/usr/bin/env bash
# Peer comparison on workload W (see benches/peers.py): builds a local Python virtual
# environment with SciPy from PyPI, builds jounce's workload example, and prints the ratios
# measured side by side in one run. Usage: bash benches/peers.sh [repeats]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=benches/.venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --upgrade pip
  "$venv/bin/pip" install --quiet numpy scipy
fi
"$venv/bin/python" -c "import scipy, numpy; print('scipy', scipy.__version__, 'numpy', numpy.__version__)"
cargo build --release --example workload_w
"$venv/bin/python" benches/peers.py "${1:-5}"
