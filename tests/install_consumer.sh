#!/usr/bin/env bash
# Installs the build into a temporary prefix, builds tests/consumer against it with
# find_package(aerom), runs it on examples/case2.yaml, and imports the installed Python module.
set -euo pipefail
build="$1"; source_dir="$2"
prefix="$(mktemp -d)"; trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
cmake -S "$source_dir/tests/consumer" -B "$prefix/consumer-build" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$prefix/consumer-build" >/dev/null
out="$("$prefix/consumer-build/consumer" "$source_dir/examples/case2.yaml")"
echo "$out"
[[ "$out" == case2\ * ]]
test -x "$prefix/bin/aerom"
py_dir="$(ls -d "$prefix"/lib/python3*/dist-packages)"
PYTHONPATH="$py_dir" /usr/bin/python3 -c "import aerom, sys; assert aerom.__file__.startswith('$prefix'), aerom.__file__; print('python', aerom.__file__)"
