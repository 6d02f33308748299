#!/usr/bin/env bash
# The Debian packages the build and tests need, installed through apt when missing.
#
#   tools/system-deps.sh [--check] [--browser] [--windows]
#
# --check only prints what is missing (one package per line) and exits 1 if anything is.
# --browser adds Debian's chromium (the viewer's browser tests; never a downloaded one).
# --windows adds wine (the test that runs the FMUs' Windows DLLs).
# mingw-w64 (the FMUs' Windows DLLs) and wine are optional: where apt cannot install them,
# one line says so and the Linux build goes on without them.
# $QUADFMU_SYSROOT (default /) is where libraries are looked for: tests point it at a
# fake tree.
set -euo pipefail

check=false
browser=false
windows=false
for arg in "$@"; do
  case "$arg" in
    --check) check=true ;;
    --browser) browser=true ;;
    --windows) windows=true ;;
    *) echo "usage: tools/system-deps.sh [--check] [--browser] [--windows]" >&2; exit 2 ;;
  esac
done
root="${QUADFMU_SYSROOT:-}"

# bindgen (for fmi-sys) loads libclang itself: libclang.so* or libclang-<version>.so*.
# libclang-cpp.so.* is the C++ library, which bindgen cannot use.
has_libclang() {
  if [ -n "${LIBCLANG_PATH:-}" ] && compgen -G "$LIBCLANG_PATH/libclang*.so*" >/dev/null; then
    return 0
  fi
  local dir f name
  for dir in "$root"/usr/lib/llvm-*/lib "$root"/usr/lib/x86_64-linux-gnu "$root"/usr/lib64 "$root"/usr/local/lib; do
    for f in "$dir"/libclang*.so*; do
      [ -e "$f" ] || continue
      name=${f##*/}
      case "$name" in
        libclang.so*|libclang-[0-9]*.so*) return 0 ;;
      esac
    done
  done
  return 1
}

missing=()
has_libclang || missing+=(libclang-dev)
command -v xmllint >/dev/null || missing+=(libxml2-utils)
# cmake builds the OSQP solver's C sources (the Mpc controller, crate osqp-sys).
command -v cmake >/dev/null || missing+=(cmake)
# readelf: tests/test_portability.py reads the FMU libraries' symbol versions with it.
command -v readelf >/dev/null || missing+=(binutils)
# The TrueType font `quadfmu compare` writes its plots' text with.
[ -f "$root"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] || missing+=(fonts-dejavu-core)
python3 -c 'import venv, ensurepip' 2>/dev/null || missing+=(python3-venv)
# The Ray test runs its head in a network namespace with only the loopback (unshare, ip);
# tools/linux.sh installs zig under a lock (flock).
{ command -v unshare && command -v flock; } >/dev/null || missing+=(util-linux)
command -v ip >/dev/null || missing+=(iproute2)
# tools/betaflight.sh downloads Betaflight's source and builds its SITL with the host's C
# compiler (present wherever Rust links; named so a minimal machine gets them).
command -v curl >/dev/null || missing+=(curl)
command -v make >/dev/null || missing+=(make)
command -v gcc >/dev/null || missing+=(gcc)
if $browser && ! command -v chromium >/dev/null; then missing+=(chromium); fi

optional=()
command -v x86_64-w64-mingw32-gcc >/dev/null || optional+=(gcc-mingw-w64-x86-64)
command -v x86_64-w64-mingw32-g++ >/dev/null || optional+=(g++-mingw-w64-x86-64)
if $windows && [ ! -x "$root"/usr/lib/wine/wine64 ] && ! command -v wine64 >/dev/null; then optional+=(wine64); fi

# The optional ones, after the rest: a failure says so in one line and is not fatal.
install_optional() {
  [ ${#optional[@]} -eq 0 ] || $check && return 0
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "installing (optional): ${optional[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${optional[@]}" >/dev/null 2>&1 ||
      echo "quadfmu: could not install ${optional[*]}: the FMUs are built without Windows DLLs, or their test is skipped" >&2
  else
    echo "quadfmu: ${optional[*]} not installed (not root): no Windows DLLs, or their test is skipped" >&2
  fi
  return 0
}

if [ ${#missing[@]} -eq 0 ]; then
  install_optional
  exit 0
fi
if $check; then
  printf '%s\n' "${missing[@]}"
  exit 1
fi
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "installing: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  install_optional
else
  echo "error: please install the Debian packages: ${missing[*]}" >&2
  exit 1
fi
