# Sourced by the shell tests: writes a one-case JUnit file for catkin_test_results.
# write_junit SUITE CASE STATUS LOG RESULT_XML [WHY_SKIPPED]: STATUS 0 passed, "skip" skipped
# (with the reason), anything else failed (with the log's end).
write_junit() {
  local suite="$1" case_name="$2" status="$3" log="$4" result="$5" body failures skipped=0
  mkdir -p "$(dirname "$result")"
  if [ "$status" = skip ]; then
    body="<testcase classname=\"$suite\" name=\"$case_name\"><skipped message=\"${6:-}\"/></testcase>"
    failures=0
    skipped=1
  elif [ "$status" -eq 0 ]; then
    body="<testcase classname=\"$suite\" name=\"$case_name\"/>"
    failures=0
  else
    body="<testcase classname=\"$suite\" name=\"$case_name\"><failure message=\"see log\"><![CDATA[$(tail -40 "$log")]]></failure></testcase>"
    failures=1
  fi
  printf '<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="%s" tests="1" failures="%d" errors="0" skipped="%d">%s</testsuite>\n' \
    "$suite" "$failures" "$skipped" "$body" > "$result"
}
