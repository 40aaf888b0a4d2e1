#!/usr/bin/env bash
# Checks that C++ files follow the committed .clang-format (clang-format 14).
#   tests/check_format.sh            every tracked .cc/.h file
#   tests/check_format.sh REV        only the files changed since REV
# Exit 1 and the files' names when one differs; fix with clang-format-14 -i FILE
# (or `git clang-format-14` for the changed lines).
set -euo pipefail
cd "$(dirname "$0")/.."
CF=$(command -v clang-format-14 || command -v clang-format || true)
if [[ -z "$CF" ]]; then
  echo "check_format: clang-format not installed (setup.sh installs it)" >&2
  exit 1
fi
if [[ $# -gt 0 ]]; then
  mapfile -t files < <(git diff --name-only --diff-filter=ACMR "$1" -- '*.cc' '*.h')
else
  mapfile -t files < <(git ls-files '*.cc' '*.h')
fi
bad=()
for f in "${files[@]}"; do
  [[ -f "$f" ]] || continue
  if ! "$CF" --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [[ ${#bad[@]} -gt 0 ]]; then
  echo "check_format: ${#bad[@]} file(s) differ from .clang-format:" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "check_format: ${#files[@]} file(s) formatted"
