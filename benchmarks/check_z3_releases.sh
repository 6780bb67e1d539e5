#!/usr/bin/env bash
# Run the plan-sensitive tests (golden outputs, determinism) under each z3-solver release given
# (default: every release in the supported range), each in its own virtual environment under
# ${VENVS:-/tmp/z3-releases}. Prints one line per release; the README's "Supported z3 releases"
# table is made from it.   usage: benchmarks/check_z3_releases.sh [VERSION ...]
set -uo pipefail
cd "$(dirname "$0")/.."
root=${VENVS:-/tmp/z3-releases}
mkdir -p "$root"
versions=("$@")
[ ${#versions[@]} -gt 0 ] || versions=(4.12.0.0 4.12.6.0 4.13.4.0 4.14.1.0 4.15.4.0 4.16.0.0 5.0.0.0 5.1.0.0 5.3.3.0 5.4.1.0 5.4.2.0 5.5.0.0)
for v in "${versions[@]}"; do
    venv="$root/z3-$v"
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv" && "$venv/bin/python" -m pip install -q -e '.[test]' "z3-solver==$v" >/dev/null 2>&1
    fi
    got=$("$venv/bin/python" -c 'import z3; print(z3.get_version_string())' 2>/dev/null || echo "not installed")
    out=$("$venv/bin/python" -m pytest -q -p no:cacheprovider tests/test_golden_outputs.py tests/test_verifier_determinism.py 2>&1 | tail -1)
    echo "z3 $got: $out"
done
