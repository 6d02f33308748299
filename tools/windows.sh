#!/usr/bin/env bash
# Cross-builds the FMU libraries for 64-bit Windows (x86_64-pc-windows-gnu, Debian's
# mingw-w64) from the same source as the Linux ones:
#
#   tools/windows.sh CARGO_PACKAGE_FLAGS...     e.g. $(quadfmu-package models --cargo)
#
# On success prints "--windows DIR" (the packager's flag for the folder of the DLLs) and
# nothing else on stdout. Where this machine cannot (no Rust target for Windows and none to
# be had, no mingw-w64), it says why in one line on stderr, prints nothing and exits 0: the
# Linux FMUs are made as before, without binaries/win64/. QUADFMU_WINDOWS=0 skips it. A
# build that fails with the tools at hand fails (exit 1).
set -uo pipefail

target=x86_64-pc-windows-gnu
cargo=${CARGO:-cargo}
skip() {
  echo "quadfmu: no Windows binaries in the FMUs: $*" >&2
  exit 0
}

[ "${QUADFMU_WINDOWS:-1}" = 0 ] && skip "QUADFMU_WINDOWS=0"
if ! rustup target list --installed 2>/dev/null | grep -qx "$target"; then
  command -v rustup >/dev/null || skip "rustup is not here to add the $target target"
  # (A download: bounded, so a closed network costs minutes, not the whole build.)
  timeout 600 rustup target add "$target" >/dev/null 2>&1 || skip "rustup could not add the $target target"
fi
if ! command -v x86_64-w64-mingw32-gcc >/dev/null || ! command -v x86_64-w64-mingw32-g++ >/dev/null; then
  skip "mingw-w64 (gcc-mingw-w64-x86-64, g++-mingw-w64-x86-64) is not installed"
fi
# bindgen (fmi-sys) parses mingw's headers with clang, which needs GCC's own include
# folder for mm_malloc.h.
gcc_include=$(x86_64-w64-mingw32-gcc -print-file-name=include)
export BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu="-I$gcc_include"
export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc
# The dist profile, with thin LTO in 16 units instead of fat LTO in one: the DLLs are
# tested here under wine for what they compute, not for speed, and the fat build of
# sixteen DLLs cost CI four minutes (QUADFMU_WINDOWS_FAT=1 builds them as the Linux ones).
lto=()
[ "${QUADFMU_WINDOWS_FAT:-0}" = 1 ] || lto=(--config 'profile.dist.lto="thin"' --config 'profile.dist.codegen-units=16')
# With the tools here, a failing build is a fault of the source: it fails the make.
"$cargo" build --profile dist "${lto[@]}" --target "$target" "$@" >&2 || exit 1
echo "--windows target/$target/dist"
