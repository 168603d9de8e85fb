#!/usr/bin/env bash
# Runs the README's curl walk-through verbatim against the real `cocarry serve`.
#   readme_walkthrough.sh COCARRY_BINARY README.md
# The walk-through is every ```sh block that follows a `<!-- readme-test -->` line; the
# only thing set from outside is COCARRY (the server's base URL), which the block reads
# as ${COCARRY:-http://127.0.0.1:8080}. The block runs under bash -euo pipefail; its exit
# status and its output are checked here.
set -euo pipefail
binary=$1
readme=$2

work=$(mktemp -d "${TMPDIR:-/tmp}/cocarry_readme.XXXXXX")
pid=
cleanup() {
  if [ -n "$pid" ]; then kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

fail() {
  echo "readme walk-through: $*" >&2
  echo "--- block output:" >&2; cat "$work/out.txt" >&2 2>/dev/null || true
  echo "--- server log (tail):" >&2; tail -n 20 "$work/serve.err" >&2 2>/dev/null || true
  exit 1
}

awk '/^<!-- readme-test -->$/ { marked = 1; next }
     marked == 1 && /^```sh$/ { marked = 2; next }
     marked == 2 && /^```$/    { marked = 0; print ""; next }
     marked == 2               { print }' "$readme" > "$work/block.sh"
[ -s "$work/block.sh" ] || fail "no sh code block after a '<!-- readme-test -->' line in $readme"

"$binary" serve --listen 127.0.0.1:0 --data "$work/data" > "$work/serve.out" 2> "$work/serve.err" &
pid=$!
url=
for _ in $(seq 300); do
  url=$(head -n 1 "$work/serve.out" 2>/dev/null || true)
  [ -n "$url" ] && break
  kill -0 "$pid" 2>/dev/null || fail "the server exited before printing its URL"
  sleep 0.1
done
case "$url" in http://127.0.0.1:*) ;; *) fail "the server did not print its URL (got '$url')" ;; esac

status=0
(cd "$work" && COCARRY=$url bash -euo pipefail block.sh) > "$work/out.txt" 2>&1 || status=$?
cat "$work/out.txt"
[ "$status" -eq 0 ] || fail "the block exited with status $status"

# What each step of the walk-through must have printed.
expect() { grep -Eq -- "$1" "$work/out.txt" || fail "expected output matching: $1"; }
expect '^\{"status":"ok"'                                        # health
expect '^\{"id":1,"state":"(queued|running)"'                    # the submitted fast carry
expect '^\{"state":"succeeded","phase":"done","success":true'     # ... polled to its end
expect '^\{"rows":[0-9]{3,},"rate_hz":10,"names":\["t_s","phase"'  # ... its trace
expect '^t_s,phase,robot_x_m,robot_y_m,robot_yaw_rad,robot_vx_m_s$' # ... as CSV
expect '^\{"id":2,"state":"(queued|running)"'                    # the realtime carry
expect '^\{"id":2,"state":"canceled"'                            # ... canceled
expect '^409$'                                                   # ... a second cancel
expect '^\{"id":1,"state":"succeeded","finished":3,"total":3'    # the experiment
expect '^\{"trials":3,"successes":3,"columns":\['                 # ... its Table I
expect '^row,seed,success,failure_cause,waypoint_s,goal_s$'       # ... as CSV
expect '^mean,,,,[0-9.]+,[0-9.]+$'
expect '^id,type,state,phase,parcours,seed$'                     # the task list as CSV
expect '^\{"total":2,"ids":\[2,1\]\}$'                           # experiments listed, newest first
expect '^\{"id":2,"cancel_requested":true\}$'                      # the second one canceled
expect '^\{"id":2,"state":"canceled","trials":\["canceled","canceled","canceled","canceled"\]\}$'
expect '^204$'                                                   # ... and deleted
# Nothing left running: a clean shutdown.
kill -TERM "$pid"
wait "$pid" || fail "the server exited with status $? on SIGTERM"
pid=
echo "readme walk-through: ok"
