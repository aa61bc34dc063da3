#!/bin/bash
# Lists the longest C++ functions under the given folders (default: Logic Apps), longest first, as
# "LINES FILE:LINE NAME"; LINES = last line - first line + 1, from universal-ctags' line/end fields.
# Usage: scripts/longest-functions.sh [-n COUNT] [FOLDER...]   (the project's limit: 120 lines)
set -eu  # no pipefail: head closing the pipe early is not a failure
count=10
if [[ "${1:-}" == "-n" ]]; then count=$2; shift 2; fi
folders=("$@")
[[ ${#folders[@]} -eq 0 ]] && folders=(Logic Apps)
command -v ctags > /dev/null || { echo "longest-functions.sh: needs universal-ctags (apt-get install universal-ctags)" >&2; exit 2; }
ctags --languages=C++ --kinds-C++=f --fields=+ne -R -f - "${folders[@]}" 2> /dev/null |
  awk -F'\t' '{ s = ""; e = ""
                for (i = 4; i <= NF; ++i) { if ($i ~ /^line:/) s = substr($i, 6); if ($i ~ /^end:/) e = substr($i, 5) }
                if (s != "" && e != "") print e - s + 1, $2 ":" s, $1 }' |
  sort -k1,1nr | head -n "$count"
