#!/usr/bin/env bash
# cppcheck over the project's C, in the three scalar builds of the core.
set -euo pipefail
dirs=()
for d in "$@"; do [ -d "$d" ] && dirs+=("$d"); done
files=$(find "${dirs[@]}" -name '*.c' -not -path '*/corpus/*' | sort)
[ -n "$files" ] || { echo "lint: no C files"; exit 0; }
incs="${LINT_INCLUDES:--Ifirmware/core -Ifirmware/config -Ifirmware/hal -Isim -Itests/support}"
status=0
for def in REAL_DOUBLE REAL_FLOAT REAL_FIXED; do
    # shellcheck disable=SC2086
    if ! cppcheck --quiet --error-exitcode=1 --std=c11 --enable=warning,performance,portability \
        --inline-suppr --suppress=missingIncludeSystem --suppress=unmatchedSuppression \
        -D$def -D__GNUC__ $incs $files; then
        echo "FAIL: cppcheck with -D$def"
        status=1
    fi
done
[ $status -eq 0 ] && echo "PASS: lint: cppcheck clean ($(echo "$files" | wc -l) files, double/float/fixed)"
exit $status
