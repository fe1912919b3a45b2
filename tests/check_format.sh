#!/usr/bin/env bash
# Fails when a C++ source is not formatted as .clang-format says.
# Usage: check_format.sh SOURCE_ROOT
set -u
cd "$1" || exit 1
mapfile -t files < <(find lib plugins pipelines tests \( -name '*.cpp' -o -name '*.h' \) | sort)
if ! clang-format --dry-run --Werror "${files[@]}"; then
  echo "FAIL: not formatted; run: clang-format -i \$(git ls-files '*.cpp' '*.h')"
  exit 1
fi
echo "ok: ${#files[@]} files formatted"
