#!/usr/bin/env bash
# The paper's Table 2, regenerated: experiments/scripts/tables.py table2 OUT (its header: protocol, SCALE and
# the environment it reads). Writes OUT/table2.md and OUT/table2.csv.
#   SCALE=tiny|small|paper experiments/scripts/table2.sh [OUT=out/tables]
set -euo pipefail
exec /usr/bin/python3 "$(dirname "$0")/tables.py" table2 "${1:-out/tables}"
