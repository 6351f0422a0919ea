#!/usr/bin/env bash
# partner.train_<P>kg (ctest fixture partner_run_<P>kg): trains the reduced scenario at one other payload with
# cocarry-run (demonstrations, training, a normal reproduction: ~1 min alone on the 2-core machine), so that the
# partner behaviours run on models of that payload too (pipeline.reduced trains at 3 kg only).
#   train_payload.sh BIN_DIR SCENARIO OUT_DIR PAYLOAD_KG [cocarry-run args...]
set -uo pipefail
BIN=${1:?usage: train_payload.sh BIN SCENARIO OUT PAYLOAD}
SCENARIO=${2:?}
OUT=${3:?}
PAYLOAD=${4:?}
shift 4
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ "${COCARRY_NETNS:-}" == 1 ]] || fail "not inside a cocarry-netns namespace"
rm -rf "$OUT"
# The main job's transport and recorder (mpudpm, cocarry-logger: about a third less CPU per lockstep tick,
# BENCHMARKS.md "Session 7"); the models are files, read by the behaviours' runs on any bus.
PATH="$BIN:$PATH" cocarry-run --lcm-url 'mpudpm://239.255.76.67:7668?ttl=0' --recorder cocarry-logger \
  --scenario "$SCENARIO" --payloads "$PAYLOAD" --out "$OUT" --no-plots --stage-timeout-s 300 "$@" ||
  fail "cocarry-run failed at $PAYLOAD kg"
ls "$OUT"/models/*kg/lift.json >/dev/null 2>&1 || fail "no models in $OUT/models"
echo PASS
