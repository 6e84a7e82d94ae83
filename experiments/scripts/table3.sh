#!/usr/bin/env bash
# The paper's Table 3, regenerated: experiments/scripts/tables.py table3 OUT (its header: protocol, SCALE and
# the environment it reads). Writes OUT/table3.md and OUT/table3.csv.
#   SCALE=tiny|small|paper experiments/scripts/table3.sh [OUT=out/tables]
set -euo pipefail
exec /usr/bin/python3 "$(dirname "$0")/tables.py" table3 "${1:-out/tables}"
