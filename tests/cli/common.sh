# Shared by the command-line tests, sourced as `source common.sh TRIAX_BINARY DATA_DIR`: sets
# $triax and $data (absolute), moves into a fresh temporary directory removed at exit, and gives
# counters, a runner with a timeout, and checks.
if [[ $# -ne 2 || ! -x $1 || ! -d $2 ]]; then
  echo "usage: $0 TRIAX_BINARY DATA_DIR (an executable and a directory)" >&2
  exit 2
fi
triax=$(realpath "$1")
data=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"

passed=0
failed=0
pass() { passed=$((passed + 1)); echo "ok: $1"; }
fail() {
  failed=$((failed + 1))
  echo "FAILED: $1" >&2
  if [[ -n ${2:-} && -f $2 ]]; then sed 's/^/    | /' "$2" >&2; fi
}

# run LOG ARGS...: runs triax with ARGS, stdout and stderr to LOG, exit status to $rc
# (124: killed after $RUN_TIMEOUT seconds).
rc=0
RUN_TIMEOUT=120
run() {
  local log=$1
  shift
  rc=0
  timeout "$RUN_TIMEOUT" "$triax" "$@" >"$log" 2>&1 || rc=$?
}

# expect_ok NAME LOG: the last run succeeded.
expect_ok() {
  if [[ $rc -eq 0 ]]; then pass "$1"; else fail "$1: exit status $rc" "$2"; fi
}

# expect_error NAME LOG OUTPUT TEXT...: the last run failed with a message (not a crash),
# its output mentions every TEXT, and the OUTPUT file was not written.
expect_error() {
  local name=$1 log=$2 out=$3
  shift 3
  if [[ $rc -eq 0 ]]; then fail "$name: exit status 0, expected an error" "$log"; return; fi
  if [[ $rc -eq 124 || $rc -ge 128 ]]; then fail "$name: timed out or killed (exit status $rc)" "$log"; return; fi
  local text
  for text in "$@"; do
    if ! grep -qF -- "$text" "$log"; then fail "$name: message does not contain '$text'" "$log"; return; fi
  done
  if [[ -e $out ]]; then fail "$name: output file $out was written" "$log"; return; fi
  if compgen -G '*.tmp.*' >/dev/null; then fail "$name: a temporary file was left behind" "$log"; return; fi
  pass "$name"
}

# check NAME COMMAND...: COMMAND succeeds.
check() {
  local name=$1
  shift
  if "$@"; then pass "$name"; else fail "$name"; fi
}

