#!/usr/bin/env bash
# The project's formatter: clang-format with the checked-in .clang-format over every C++ file git tracks.
#
#   bash scripts/format.sh           # format the tree in place
#   bash scripts/format.sh --check   # list what is not formatted and exit 1 (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
FORMAT=${CLANG_FORMAT:-clang-format}
if ! command -v "$FORMAT" >/dev/null; then
  echo "format: $FORMAT not found (bash scripts/setup.sh installs it)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files '*.h' '*.cpp')
case "${1:-}" in
  --check) "$FORMAT" --dry-run -Werror "${files[@]}" ;;
  "") "$FORMAT" -i "${files[@]}" ;;
  *) echo "format: unknown option $1 (expected --check)" >&2; exit 2 ;;
esac
