#!/usr/bin/env bash
# Builds the FMU libraries for Linux x86_64 against glibc 2.17 (manylinux2014's baseline:
# RHEL/CentOS 7 and later, Ubuntu 14.04 and later), from the same source with the same
# rustc as a native build; zig, through cargo-zigbuild, links them against glibc 2.17's
# symbol versions and compiles the C in them (OSQP):
#
#   tools/linux.sh -p CRATE...              e.g. $(quadfmu-package models --cargo)
#   tools/linux.sh test CARGO_TEST_ARGS...  cargo test built the same way (tests/test_portability.py)
#
# The libraries are left where a native `cargo build --profile dist` leaves them and the
# packager reads them, target/dist/lib<crate>.so; target/dist/linux-build.txt says how they
# were built. zig (PyPI's ziglang) and cargo-zigbuild are pip-installed on the first run
# into a venv of their own, ~/.cache/quadfmu/zigbuild-<digest of tools/zigbuild-requirements.txt,
# which pins them>: outside the tree, because zig prints its header paths relative to the
# working directory when they lie under it, and bindgen runs elsewhere. Where they cannot
# be had (no python3 venv, PyPI unreachable) or QUADFMU_OLD_GLIBC=0, one line on stderr
# says so and the native build runs instead: its libraries need this machine's glibc. A
# build that fails with the tools at hand fails (exit 1). In test mode, no tools means exit
# 77 (skip).
set -uo pipefail

glibc=2.17
target=x86_64-unknown-linux-gnu
cargo=${CARGO:-cargo}
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 1
pins=tools/zigbuild-requirements.txt
tools=${XDG_CACHE_HOME:-$HOME/.cache}/quadfmu/zigbuild-$(sha256sum "$pins" | cut -c1-16)

mode=build
if [ "${1:-}" = test ]; then
  mode=test
  shift
else
  crates=()
  while [ $# -gt 0 ]; do
    [ "$1" = -p ] && [ $# -ge 2 ] || { echo "usage: tools/linux.sh -p CRATE... | test CARGO_TEST_ARGS..." >&2; exit 2; }
    crates+=("$2")
    shift 2
  done
  [ ${#crates[@]} -gt 0 ] || { echo "usage: tools/linux.sh -p CRATE... | test CARGO_TEST_ARGS..." >&2; exit 2; }
fi

# The native build, when zig cannot be had: $1 says why.
native() {
  local why="$1; they need this machine's $(getconf GNU_LIBC_VERSION 2>/dev/null || echo glibc)"
  echo "quadfmu: the Linux FMU libraries are not built against glibc $glibc: $why" >&2
  [ $mode = test ] && exit 77
  local flags=()
  for c in "${crates[@]}"; do flags+=(-p "$c"); done
  "$cargo" build --profile dist "${flags[@]}" || exit 1
  echo "native: $why" >target/dist/linux-build.txt
  exit 0
}

# pip-installs the pinned tools once (under a lock: worktrees and clones share them).
install_tools() {
  [ -e "$tools/.installed" ] && [ -x "$tools/bin/cargo-zigbuild" ] && return 0
  local log=$tools.log
  mkdir -p "${tools%/*}" || native "cannot write ${tools%/*}"
  (
    flock 9 || exit 1
    [ -e "$tools/.installed" ] && exit 0
    rm -rf "$tools"
    python3 -m venv "$tools" >"$log" 2>&1 || exit 2
    # (A download: bounded, so a closed network costs minutes, not the whole build.)
    timeout 600 "$tools/bin/pip" install -q --disable-pip-version-check -r "$pins" >>"$log" 2>&1 ||
      { rm -rf "$tools"; exit 3; }
    touch "$tools/.installed"
  ) 9>"$tools.lock"
  case $? in
    0) ;;
    2) native "python3 could not make a venv (see $log)" ;;
    3) native "pip could not install ziglang and cargo-zigbuild (see $log)" ;;
    *) native "could not lock $tools.lock" ;;
  esac
}

[ "${QUADFMU_OLD_GLIBC:-1}" = 0 ] && native "QUADFMU_OLD_GLIBC=0"
install_tools
# This venv's zig, never another one on PATH.
export CARGO="$cargo"
export CARGO_ZIGBUILD_PYTHON_PATH=$tools/bin/python3
zigbuild=("$tools/bin/cargo-zigbuild")

if [ $mode = test ]; then
  exec "${zigbuild[@]}" test --profile dist --target "$target.$glibc" "$@"
fi
flags=()
for c in "${crates[@]}"; do flags+=(-p "$c"); done
"${zigbuild[@]}" zigbuild --profile dist --target "$target.$glibc" "${flags[@]}" || exit 1
# Replace, never write through: target/dist/lib*.so may be cargo's hard links into deps/.
mkdir -p target/dist
for c in "${crates[@]}"; do
  lib=lib${c//-/_}.so
  rm -f "target/dist/$lib"
  cp "target/$target/dist/$lib" "target/dist/$lib" || exit 1
done
echo "glibc $glibc: $("$tools/bin/cargo-zigbuild" --version), zig $("$tools/bin/python3" -m ziglang version)" \
  >target/dist/linux-build.txt
