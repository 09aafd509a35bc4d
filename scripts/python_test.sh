#!/usr/bin/env bash
# The Python package's tests: builds granstokes into a local virtual
# environment (python/.venv, made once) with maturin, and runs pytest on
# python/tests. The wheel is built from the workspace's target directory,
# so after `cargo build --release` only the extension is compiled.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=python/.venv
test -x "$venv/bin/python" || python3 -m venv "$venv"
# maturin's build backend runs the `maturin` of the environment.
export PATH="$PWD/$venv/bin:$PATH"
pip=("$venv/bin/pip" install -q --disable-pip-version-check)
"${pip[@]}" -r python/requirements-test.txt
"${pip[@]}" --no-build-isolation ./python
"$venv/bin/pytest" -q python/tests
