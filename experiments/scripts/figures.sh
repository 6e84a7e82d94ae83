#!/usr/bin/env bash
# The appendix's figures: per table and skill, success % against env type, one line per method, error bars
# the std over seeds, the paper's means dotted; OUT/figures/<table>_<skill>.png and .pdf, from the CSVs the
# table scripts wrote into OUT. Needs matplotlib (bash scripts/setup.sh --analysis).
#   experiments/scripts/figures.sh [OUT=out/tables]
set -euo pipefail
exec /usr/bin/python3 "$(dirname "$0")/tables.py" figures "${1:-out/tables}"
