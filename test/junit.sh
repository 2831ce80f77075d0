# Sourced by the shell tests: writes a one-case JUnit file for catkin_test_results.
# write_junit SUITE CASE STATUS LOG RESULT_XML
write_junit() {
  local suite="$1" case_name="$2" status="$3" log="$4" result="$5" body failures
  mkdir -p "$(dirname "$result")"
  if [ "$status" -eq 0 ]; then
    body="<testcase classname=\"$suite\" name=\"$case_name\"/>"
    failures=0
  else
    body="<testcase classname=\"$suite\" name=\"$case_name\"><failure message=\"see log\"><![CDATA[$(tail -40 "$log")]]></failure></testcase>"
    failures=1
  fi
  printf '<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="%s" tests="1" failures="%d" errors="0">%s</testsuite>\n' \
    "$suite" "$failures" "$body" > "$result"
}
