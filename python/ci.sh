#!/usr/bin/env bash
# The Python package's CI, from nothing: a fresh venv in a temporary folder, `pip install` of
# this folder (maturin builds the extension through pip's PEP 517 hook), the test
# dependencies, then pytest. Exits non-zero when any step fails, and when pytest collects
# no tests (its exit status 5). PYTHON picks the interpreter (default python3, >= 3.10).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
py="${PYTHON:-python3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

echo "== python: fresh venv ($("$py" --version))"
"$py" -m venv "$tmp/venv"
# shellcheck disable=SC1091
. "$tmp/venv/bin/activate"
python -m pip install -q --upgrade pip

# The test dependencies download while the extension compiles (two pip processes on disjoint
# packages: the build needs none of them, numpy comes with the test set).
echo "== python: test dependencies (in the background)"
python -m pip install -q pytest numpy pytransform3d "dask[array]" distributed laspy lazrs \
  modern_robotics >"$tmp/deps.log" 2>&1 &
deps=$!

echo "== python: pip install ./python"
start=$(date +%s)
python -m pip install -q --no-deps "$here"
echo "   built and installed in $(( $(date +%s) - start )) s"

if ! wait "$deps"; then
  cat "$tmp/deps.log" >&2
  echo "python CI: installing the test dependencies failed" >&2
  exit 1
fi
# the package's own dependency (numpy >= 1.23) came with the test set
python -c "import numpy, sys; sys.exit(tuple(map(int, numpy.__version__.split('.')[:2])) < (1, 23))"

echo "== python: pytest python/tests"
cd "$tmp"
set +e
python -m pytest -q -p no:cacheprovider "$here/tests"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "python CI: pytest collected no tests" >&2
  exit 1
fi
if [ "$rc" -ne 0 ]; then
  echo "python CI: pytest failed (exit $rc)" >&2
  exit "$rc"
fi
echo "python CI: all steps passed"
