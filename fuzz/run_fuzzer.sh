#!/usr/bin/env bash
# run_fuzzer.sh FUZZER SCRATCH_DIR CORPUS_DIR [libFuzzer options...]
# A bounded libFuzzer run that starts from the repository corpus but writes new inputs (and crash artifacts) only
# into SCRATCH_DIR, so a test run never changes the repository. Limits: 2 GB RSS, 256 MB per allocation (a guard
# that lets an absurd length through shows up as a malloc-limit crash), 5 s per input.
set -euo pipefail
fuzzer=${1:?usage: run_fuzzer.sh FUZZER SCRATCH_DIR CORPUS_DIR [options]}
scratch=${2:?}
corpus=${3:?}
shift 3
mkdir -p "$scratch/new" "$scratch/artifacts"
exec "$fuzzer" -rss_limit_mb=2048 -malloc_limit_mb=256 -timeout=5 -print_final_stats=1 \
  -artifact_prefix="$scratch/artifacts/" "$@" "$scratch/new" "$corpus"
