#!/usr/bin/env bash
# faults.model_ingest: the controller's GMM model ingestion over the bus (cocarry-fault-models: invalid models are
# refused and the one in use kept, a newer version replaces an older one and never the reverse, a burst of models
# is taken in full). Plant (lockstep) + controller (idle: the models are not used, only ingested).
#
#   model_ingest.sh BIN_DIR
set -uo pipefail
BIN=${1:?usage: model_ingest.sh BIN_DIR}
source "$(dirname "$0")/lib.sh"
start plant "$BIN/cocarry-plant" --clock lockstep
start controller "$BIN/cocarry-controller" --mode idle
"$BIN/cocarry-fault-models" --burst 200
rc=$?
alive "$(bgpid plant)" "$(bgpid controller)" || fail "a process died"
grep -E "accepted|model" "$WORK/controller.log" | tail -n 20
[[ $rc -eq 0 ]] || fail "model ingestion checks failed"
echo PASS
