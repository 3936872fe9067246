#!/usr/bin/env bash
# tests/hil/help_check.sh - tools that explain themselves (issue 20): every option of tools/hil,
# tools/replay and armsim has a one-line description in --help, and an unknown option or a bad
# value is refused (exit 2) with the option's description line.
set -uo pipefail
: "${BUILD:?set BUILD}"
fails=0
pass() { echo "PASS: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
# tools/hil, tools/replay: every option argparse knows has a help line (none suppressed but the inner ones)
for t in hil replay; do
    python3 - "$t" <<'PY' || fails=$((fails + 1))
import argparse, importlib.machinery, importlib.util, sys
t = sys.argv[1]
spec = importlib.util.spec_from_loader(t, importlib.machinery.SourceFileLoader(t, "tools/" + t))
m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)
ap = m.parser()
opts = [a for a in ap._actions if a.option_strings and a.help != argparse.SUPPRESS]
inner = [a.option_strings[0] for a in ap._actions if a.help == argparse.SUPPRESS]
bad = [a.option_strings[0] for a in opts if not a.help or "\n" in a.help]
help_text = ap.format_help()
missing = [a.option_strings[-1] for a in opts if a.option_strings[-1] not in help_text]
ok = not bad and not missing and len(opts) >= 8
print("%s: tools/%s --help: %d options, each with a one-line description (undocumented: %s; internal, hidden: %s)" %
      ("PASS" if ok else "FAIL", t, len(opts), ", ".join(bad + missing) or "none", ", ".join(inner) or "none"))
sys.exit(0 if ok else 1)
PY
done
refused() { # NAME EXPECT_LINE CMD...: exit 2 and the option's description line on stderr
    local name=$1 want=$2; shift 2
    local err; err=$("$@" 2>&1 >/dev/null); local rc=$?
    if [ $rc -eq 2 ] && grep -qF -- "$want" <<<"$err"; then pass "$name refused with its line"; else
        fail "$name refused with its line (exit $rc: $(tr '\n' '|' <<<"$err"))"; fi
}
refused "tools/hil --speed 0" "--speed X " tools/hil --watch x.ini --out /tmp/x --speed 0
refused "tools/hil --jobs two" "--jobs N " tools/hil x.ini --out /tmp/x --jobs two
refused "tools/hil --progress 2" "--progress P " tools/hil --traj-wait 1 --progress 2
refused "tools/hil --bogus" "tools/hil --help" tools/hil --bogus
refused "tools/hil --watch-time 100" "--watch-time S " tools/hil --watch config/scenarios/lau_wai_line.ini --out /tmp/x --watch-time 100
refused "tools/replay --loop 0" "--loop N " tools/replay x --loop 0
sim="$BUILD/bin/armsim"
n=$("$sim" --help | grep -cE '^  --[a-z-]+ .*[a-z]')
[ "$n" -ge 12 ] && pass "armsim --help: $n options, one line each" || fail "armsim --help: $n option lines"
refused "armsim --idle-exit x" "--idle-exit S " "$sim" --idle-exit x
refused "armsim --mode fast" "--mode lockstep|realtime " "$sim" --mode fast
refused "armsim --can (no value)" "--can IFACE " "$sim" --can
refused "armsim --bogus" "armsim --help" "$sim" --bogus
[ $fails -eq 0 ]
