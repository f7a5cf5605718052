#!/usr/bin/env bash
# The repository's test command: installs what the tests check against, then runs every test of the
# workspace (`cargo test --workspace`; extra arguments are passed on, e.g. `tools/test.sh -p gearsfd`).
#
# - Python: a venv with tools/python/requirements.txt (official mcap reader, jsonschema, nolds) and
#   tools/replay/requirements.txt (rerun-sdk 0.36.3), named to the tests by GEARSFD_PYTHON;
# - Debian's chromium and `npm ci` in tools/browser (playwright-core) for the screenshot tests;
# - Debian's slurm-wlm and munge, and a one-node cluster (tools/slurm/local-cluster.sh) for tests/slurm.rs,
#   stopped again when the tests end.
# Needs root (apt-get, the Slurm daemons, the tmpfs of tests/robust_io.rs). No test skips a missing tool:
# it fails, naming what is missing. The build cache and the venv live in ~/.cache/gearsfd (CARGO_TARGET_DIR
# and GEARSFD_VENV override them), outside the clone, so repeated runs are incremental.
set -euo pipefail
cd "$(dirname "$0")/.."
cache="${HOME:-/root}/.cache/gearsfd"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$cache/target}"
mkdir -p "$CARGO_TARGET_DIR"

venv="${GEARSFD_VENV:-$cache/venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
# through the interpreter: a venv whose pip script is missing still has the pip module (or gets it back)
"$venv/bin/python" -m pip --version >/dev/null 2>&1 || "$venv/bin/python" -m ensurepip --upgrade >/dev/null
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tools/python/requirements.txt \
  -r tools/replay/requirements.txt
export GEARSFD_PYTHON="$venv/bin/python"

packages=()
command -v chromium >/dev/null 2>&1 || packages+=(chromium)
{ [ -x /usr/sbin/slurmctld ] && [ -x /usr/sbin/munged ] && command -v sbatch >/dev/null; } || packages+=(slurm-wlm munge)
if [ ${#packages[@]} -gt 0 ]; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${packages[@]}" >/dev/null
fi
(cd tools/browser && npm ci --no-audit --no-fund --loglevel=error)

trap 'tools/slurm/local-cluster.sh down || true' EXIT
tools/slurm/local-cluster.sh up
cargo test --locked --workspace "$@"
