#!/bin/sh
# test_chain.sh ARCHSIM — continuation on the command line (issue 10; docs/cli.md "run --from",
# "chain"; docs/cache.md "Lineage and continuation") on cheap scenes (Q = 20, a 4-point head,
# t_end = 2).
# Expected outcome: every check passes —
#   - run --from RESULT.json starts from the parent's final shape (the child's first sample has
#     the parent's last tangent angles) and records the parent's key in scene.initial.parent;
#   - chain runs its steps in order, each step's parent the previous step's key; the same step
#     (kappa_c = 2.5) from two different parents (a fresh start, and the step 3 state) has two
#     keys; a repeated chain is answered from DIR/steps without running anything or rewriting
#     a file; a chain that shares a prefix reuses it;
#   - a child of a missing parent (no such key in the database, no database, no file) and of an
#     incompatible parent (another numerics.Q) is refused with exit 2 (3 for a missing file)
#     naming the field; a chain whose step ends on a budget stops there (exit 14) and names the
#     step, later steps not_run; a chain step whose override changes numerics.Q is refused
#     (exit 2) with numerics.Q in its row;
#   - SIGTERM during a step cancels it: exit 15, nothing stored for the step, and the row says
#     canceled (the handler is shared with archsim cusp: cli_stop_catch);
#   - archsim hysteresis draws a chain table's up and down branches and lists the values
#     visited both ways.
set -u
A=$1
NAME=chain
. "$(dirname "$0")/cli_testlib.sh"
QUICK="--set numerics.Q=20 --set numerics.head_nf=2 --set numerics.head_nq=4 --set run.t_end=2"
Q=20

# run --from a result file.
expect 0 run --defaults --quiet $QUICK --out "$T/p.json"
expect 0 run --from "$T/p.json" --set params.kappa_c=2.5 --quiet --out "$T/c.json"
grep -q '"initial":{[^}]*"parent":"[0-9a-f]\{64\}"' "$T/c.json" ||
    fail "run --from: no initial.parent in the child's scene"
grep -q '"kappa_c":2.5' "$T/c.json" || fail "run --from: kappa_c not stepped"
expect 0 export "$T/p.json" "$T/pcsv"
expect 0 export "$T/c.json" "$T/ccsv"
# Column 5 is theta: the parent's last sample (Q + 1 joints) against the child's first.
tail -n $((Q + 1)) "$T/pcsv/waveform.csv" | cut -d, -f5 >"$T/th_p"
sed -n "2,$((Q + 2))p" "$T/ccsv/waveform.csv" | cut -d, -f5 >"$T/th_c"
cmp -s "$T/th_p" "$T/th_c" || fail "run --from: the child does not start at the parent's final shape: $(paste -d' ' "$T/th_p" "$T/th_c" | head -3)"
# X0 reset: the child's first joint is at the origin.
sed -n 2p "$T/ccsv/waveform.csv" | grep -q '^0,0,0,0,' || fail "run --from: X0 not reset: $(sed -n 2p "$T/ccsv/waveform.csv")"

# Refusals: another Q (exit 2 naming numerics.Q), a failed parent, missing parents.
expect 2 run --from "$T/p.json" --set numerics.Q=40 --quiet
grep -q 'numerics.Q' "$T/err" || fail "run --from, other Q: $(cat "$T/err")"
# (no periodic stop: 1000 tau_d cannot end by itself before the 0.01 s budget)
expect 14 run --defaults $QUICK --set run.t_end=1000 --set run.stop_when_periodic=false \
    --set run.wall_budget=0.01 --quiet --out "$T/w.json"
expect 2 run --from "$T/w.json" --quiet
grep -q 'from: .*wall_budget' "$T/err" || fail "run --from a wall_budget parent: $(cat "$T/err")"
K=0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef
expect 2 run --from $K --db "$T/none.db" --quiet
grep -q 'no database' "$T/err" || fail "run --from KEY without a database: $(cat "$T/err")"
expect 3 run --from "$T/missing.json" --quiet
expect 2 run --defaults --db "$T/x.db" --quiet

# A chain up and down: 2.5 3 2.5 (the last step 2.5 from the 3 state).
C="$T/ch"
expect 0 chain --defaults $QUICK --step params.kappa_c=2.5:0.5:3,2.5 --out "$C"
n=$(wc -l <"$C/chain.csv")
[ "$n" -eq 4 ] || fail "chain: chain.csv has $n lines, expected 4: $(cat "$C/chain.csv")"
head -n 1 "$C/chain.csv" | grep -q '^step,params.kappa_c,stop_reason,beat_class,.*,wall_s,status,cached,key,parent,error$' ||
    fail "chain: header $(head -n 1 "$C/chain.csv")"
col() { sed -n "$(($1 + 2))p" "$C/chain.csv" | awk -F, -v c="$2" '{print $(NF - c)}'; }
k0=$(col 0 2); k1=$(col 1 2); k2=$(col 2 2)
p0=$(col 0 1); p1=$(col 1 1); p2=$(col 2 1)
[ -z "$p0" ] || fail "chain: step 0 has a parent ($p0)"
[ "$p1" = "$k0" ] || fail "chain: step 1's parent $p1 is not step 0's key $k0"
[ "$p2" = "$k1" ] || fail "chain: step 2's parent $p2 is not step 1's key $k1"
[ "$k0" != "$k2" ] || fail "chain: kappa_c 2.5 from two parents has one key"
for k in "$k0" "$k1" "$k2"; do
    [ -s "$C/steps/$k.json" ] || fail "chain: no steps/$k.json"
done
grep -q "\"parent\":\"$k1\"" "$C/steps/$k2.json" || fail "chain: step 2's result does not name its parent"
# Step 0 is the fresh start `archsim scene --key` knows.
want=$("$A" scene --defaults $QUICK --set params.kappa_c=2.5 --key)
[ "$k0" = "$want" ] || fail "chain: step 0 key $k0, archsim scene --key $want"
# Step 1 is what run --from step 0 computes.
expect 0 run --from "$C/steps/$k0.json" --set params.kappa_c=3 --quiet --out "$T/s1.json"
# (The same scene and state; the files differ only in the wall times of cost.)
grep -o '"z_final":\[[^]]*\]' "$T/s1.json" >"$T/z1"
grep -o '"z_final":\[[^]]*\]' "$C/steps/$k1.json" >"$T/z2"
[ -s "$T/z1" ] && cmp -s "$T/z1" "$T/z2" || fail "chain: step 1's final state differs from run --from step 0"
grep -o '"scene":{.*},"status"' "$T/s1.json" >"$T/sc1"
grep -o '"scene":{.*},"status"' "$C/steps/$k1.json" >"$T/sc2"
[ -s "$T/sc1" ] && cmp -s "$T/sc1" "$T/sc2" || fail "chain: step 1's scene differs from run --from step 0"
grep -c ',ok,0,' "$C/chain.csv" | grep -q '^3$' || fail "chain: not 3 computed ok rows: $(cat "$C/chain.csv")"
cp "$C/chain.csv" "$T/updown.csv"

# Repeated: answered from the stored steps, nothing rewritten.
ls -l --time-style=full-iso "$C/steps" >"$T/ls1"
expect 0 chain --defaults $QUICK --step params.kappa_c=2.5:0.5:3,2.5 --out "$C"
grep -q '3 steps, 3 stored already' "$T/err" || fail "chain repeated: $(cat "$T/err")"
grep -c ',ok,1,' "$C/chain.csv" | grep -q '^3$' || fail "chain repeated: rows not cached: $(cat "$C/chain.csv")"
ls -l --time-style=full-iso "$C/steps" >"$T/ls2"
cmp -s "$T/ls1" "$T/ls2" || fail "chain repeated: stored steps were rewritten"
# A longer chain with the same prefix reuses it.
expect 0 chain --defaults $QUICK --step params.kappa_c=2.5,3,2.5,2 --out "$C"
grep -q '4 steps, 3 stored already' "$T/err" || fail "chain prefix: $(cat "$T/err")"

# A chain from a parent (--from), and from a key in a database that lacks it.
expect 0 chain --from "$C/steps/$k1.json" --step params.kappa_c=2.5 --out "$C" --quiet
k=$(sed -n 2p "$C/chain.csv" | awk -F, '{print $(NF - 2)}')
[ "$k" = "$k2" ] || fail "chain --from step 1: key $k, expected step 2's $k2"
expect 2 chain --from $K --db "$T/none.db" --step params.kappa_c=2.5 --out "$T/x" --quiet

# A failed step stops the chain and says which (step 1, 1000 tau_d without a periodic stop,
# cannot end by itself before its 0.01 s budget).
F="$T/fail"
expect 14 chain --defaults $QUICK --set run.t_end=1000 --set run.stop_when_periodic=false \
    --step run.wall_budget=0,0.01,0 \
    --step run.t_end=2,1000,2 --out "$F"
grep -q 'step 1 (wall_budget=0.01 t_end=1000) ended with wall_budget.*1 of 3 steps not run' "$T/err" ||
    fail "chain failure message: $(cat "$T/err")"
sed -n 3p "$F/chain.csv" | grep -q ',wall_budget,0,' || fail "chain failure row: $(sed -n 3p "$F/chain.csv")"
sed -n 4p "$F/chain.csv" | grep -q ',not_run,,' || fail "chain not_run row: $(sed -n 4p "$F/chain.csv")"
# A step that changes the state's size is refused naming the field.
expect 2 chain --defaults $QUICK --step numerics.Q=20,40 --out "$T/q"
sed -n 3p "$T/q/chain.csv" | grep -q 'invalid.*numerics.Q' || fail "chain Q row: $(cat "$T/q/chain.csv")"
grep -q 'step 1 (Q=40) refused: numerics.Q' "$T/err" || fail "chain Q message: $(cat "$T/err")"

# The hysteresis picture of the up-down chain: both branches drawn, kappa_c 2.5 visited both
# ways (the short runs never beat, so their periods are undefined: "—", not two beats).
expect 0 hysteresis "$T/h.svg" "$T/updown.csv=up-down" --y beats_simulated --markdown
tail -n 1 "$T/h.svg" | grep -q '^</svg>$' || fail "hysteresis: SVG not closed"
n=$(grep -c '<polyline' "$T/h.svg")
[ "$n" -eq 2 ] || fail "hysteresis: $n branches drawn, expected 2 (up, down)"
# Up 2.5 -> 3 (solid), down 3 -> 2.5 (dashed): two points each, the turning step in both.
pts=$(grep '<polyline' "$T/h.svg" | sed 's/.*points="\([^"]*\)".*/\1/' | awk '{print NF}' | tr '\n' ' ')
[ "$pts" = "2 2 " ] || fail "hysteresis: branch sizes '$pts', expected '2 2 '"
grep '<polyline' "$T/h.svg" | sed -n 2p | grep -q 'stroke-dasharray' || fail "hysteresis: down branch not dashed"
grep -q '^| 2.5 |.*| — |$' "$T/out" || fail "hysteresis markdown: $(cat "$T/out")"
grep -q '1 values visited both ways, 0 with two coexisting beats' "$T/out" ||
    fail "hysteresis count: $(cat "$T/out")"
expect 2 hysteresis "$T/h.svg" "$T/updown.csv" --y nope
expect 2 hysteresis "$T/h.svg"
expect 0 help hysteresis

# SIGTERM mid-step: a step that cannot end by itself within the test (t_end 1e5, no periodic
# stop) is cancelled; exit 15 and no step file. The signal goes once archsim chain has its
# handlers installed (catching), however slowly it starts; the chain must then stop (60 s, a
# hang guard; the time it took is printed).
"$A" chain --defaults $QUICK --set run.t_end=1e5 --set run.stop_when_periodic=false \
    --step params.kappa_c=1.5 --out "$T/term" --quiet 2>"$T/term.err" &
pid=$!
catching $pid || fail "chain: SIGTERM never caught: $(cat "$T/term.err")"
sleep 1 # lets the step get under way; nothing below depends on it
kill -TERM $pid
ended $pid 60 || fail "chain after SIGTERM: still running 60 s later"
echo "chain stopped about $waited s after SIGTERM" >&2
wait $pid
rc=$?
[ "$rc" -eq 15 ] || fail "chain after SIGTERM: exit $rc, expected 15: $(cat "$T/term.err")"
[ -z "$(ls "$T/term/steps" 2>/dev/null)" ] || fail "chain after SIGTERM: a step was stored: $(ls "$T/term/steps")"

# Usage errors.
expect 2 chain --defaults $QUICK --out "$T/none"
expect 2 chain --defaults --step params.kappa_c=1,2 --step params.M=1 --out "$T/none"
expect 2 chain - --step params.kappa_c=1 --out "$T/none"
expect 0 help chain
[ "$fails" -eq 0 ] || { echo "$fails failure(s)" >&2; exit 1; }
echo "test_chain: all passed"
