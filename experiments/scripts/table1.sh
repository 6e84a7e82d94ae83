#!/usr/bin/env bash
# The paper's Table 1, regenerated: experiments/scripts/tables.py table1 OUT (its header: protocol, SCALE and
# the environment it reads). Writes OUT/table1.md and OUT/table1.csv.
#   SCALE=tiny|small|paper experiments/scripts/table1.sh [OUT=out/tables]
set -euo pipefail
exec /usr/bin/python3 "$(dirname "$0")/tables.py" table1 "${1:-out/tables}"
