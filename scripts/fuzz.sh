#!/usr/bin/env bash
# Runs every fuzz target of fuzz/ for SECONDS each (default 60), seeded from the test inputs.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and a C++ compiler. On a stable toolchain the
# targets run without a sanitizer (`--sanitizer none`); panics and aborts are still caught.
# FUZZ_TARGET_DIR, when set, is the cargo target directory of the fuzz build.
# A crash leaves its input in fuzz/artifacts/TARGET/; minimise it with
# `cargo fuzz tmin TARGET --sanitizer none fuzz/artifacts/TARGET/crash-…` and add it to
# tests/bad-inputs/ as a regression case (see docs/robustness.md).
set -euo pipefail

seconds="${1:-60}"
shift || true
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root/fuzz"

all=(vrml_parse semantics_parse fdt_read fap_read obj_parse gltf_read)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")

# Seeds: the shipped test inputs of each format, and the bad-input corpus.
shopt -s nullglob globstar
seed_list() {
    case "$1" in
        vrml_parse) echo tests/vrml/**/*.wrl tests/heads/*.wrl tests/bad-inputs/vrml-*/*.wrl* ;;
        semantics_parse) echo tests/semantics/**/*.toml tests/semantics/**/*.tsv tests/heads/*.toml tests/bad-inputs/sem-*/*.toml ;;
        fdt_read) echo tests/fdt/*.fdt tests/bad-inputs/fdt-*/*.fdt ;;
        fap_read) echo tests/fap/**/*.fap tests/bad-inputs/fap-*/*.fap ;;
        obj_parse) echo tests/obj/*.obj tests/bad-inputs/obj-*/*.obj ;;
        gltf_read) echo tests/gltf/*.gltf tests/gltf/*.glb tests/bad-inputs/gltf-*/*.gltf tests/bad-inputs/glb-*/*.glb ;;
    esac
}
cd "$root/fuzz"
status=0
for t in "${targets[@]}"; do
    # shellcheck disable=SC2046
    (cd "$root" && for f in $(seed_list "$t"); do
        mkdir -p "fuzz/corpus/$t"
        cp -f "$f" "fuzz/corpus/$t/seed-$(echo "$f" | tr '/' '_')"
    done)
    echo "== $t: ${seconds}s"
    if ! cargo fuzz run "$t" --sanitizer none ${FUZZ_TARGET_DIR:+--target-dir "$FUZZ_TARGET_DIR"} -- \
        -max_total_time="$seconds" -rss_limit_mb=4096 -max_len=1048576 -print_final_stats=1; then
        echo "!! $t found a crash: see fuzz/artifacts/$t/"
        status=1
    fi
done
exit "$status"
