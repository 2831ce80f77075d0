#!/usr/bin/env bash
# scripts/fuzz's short pass: each libFuzzer harness for 10 s from its seeds. Passes when at least
# four harnesses ran and none found anything (the summary line's findings=0).
# Usage: fuzz.sh REPO RESULT_XML
set -uo pipefail
root="$1" result="$2"
source "$root/test/junit.sh"
log="$(mktemp)"
bash "$root/scripts/fuzz" --seconds 10 > "$log" 2>&1
status=$?
line="$(grep '^fuzz: ' "$log" | tail -1)"
echo "${line:-fuzz: no summary line}"
if [ "$status" -eq 0 ] && [[ "$line" =~ harnesses=([0-9]+)\ executions=([0-9]+)\ findings=0$ ]] \
   && [ "${BASH_REMATCH[1]}" -ge 4 ] && [ "${BASH_REMATCH[2]}" -gt 0 ]; then
  status=0
else
  status=1
fi
write_junit fuzz short_pass "$status" "$log" "$result"
rm -f "$log"
exit "$status"
