#!/usr/bin/env bash
# scripts/soak's quick mode: one minute of the chain at 200 Hz, 320x240, in one manager. Passes
# when it estimated at least 95% of rate x duration (11,400 frames), dropped none and the
# manager's resident memory grew by under 1 MB after the warm-up.
# Usage: soak.sh REPO RESULT_XML
set -uo pipefail
root="$1" result="$2"
source "$root/test/junit.sh"
log="$(mktemp)"
bash "$root/scripts/soak" --minutes 1 > "$log" 2>&1
status=$?
line="$(grep '^soak: ' "$log" | tail -1)"
echo "${line:-soak: no summary line}"
if [ "$status" -eq 0 ] && [ -n "$line" ]; then
  /usr/bin/python3 - "$line" >> "$log" 2>&1 <<'PY' || status=1
import sys
f = dict(kv.split("=") for kv in sys.argv[1].split()[1:])
frames, dropped = int(f["frames"]), int(f["dropped"])
growth = int(f["rss_end_kb"]) - int(f["rss_start_kb"])
problems = []
if frames < 11400:
    problems.append("frames %d < 11400" % frames)
if dropped != 0:
    problems.append("dropped %d" % dropped)
if growth >= 1024:
    problems.append("RSS grew by %d kB" % growth)
print("soak check: " + ("; ".join(problems) or "passed"))
sys.exit(1 if problems else 0)
PY
else
  status=1
fi
write_junit soak one_minute_at_200hz "$status" "$log" "$result"
rm -f "$log"
exit "$status"
