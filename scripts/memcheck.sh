#!/usr/bin/env bash
# Runs the wrapper's memcheck example under valgrind and requires that no
# memory is definitely lost (and no invalid access happened).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v valgrind >/dev/null; then
    echo "memcheck: valgrind not installed, skipped (make deps installs it)"; exit 0
fi
cargo build -q -p sundials-wrap --example memcheck
log=$(mktemp)
valgrind --leak-check=full --errors-for-leak-kinds=definite --error-exitcode=99 \
    target/debug/examples/memcheck >/dev/null 2>"$log" || { cat "$log"; echo "memcheck: FAILED"; exit 1; }
if grep -q "definitely lost: 0 bytes" "$log" || grep -q "All heap blocks were freed" "$log"; then
    grep -E "ERROR SUMMARY|definitely lost|All heap blocks" "$log"
    echo "memcheck: passed"
else
    cat "$log"; echo "memcheck: FAILED"; exit 1
fi
