"""tools/system-deps.sh: which Debian packages the build still needs.

bindgen loads libclang itself (libclang.so* or libclang-<version>.so*); a machine with only
the C++ library libclang-cpp must still be told to install libclang-dev."""

import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "tools" / "system-deps.sh"


def missing(root):
    env = {k: v for k, v in os.environ.items() if k != "LIBCLANG_PATH"}
    env["QUADFMU_SYSROOT"] = str(root)
    done = subprocess.run([str(SCRIPT), "--check"], capture_output=True, text=True, env=env)
    assert done.returncode in (0, 1), done.stderr
    return done.stdout.split()


def touch(root, relative):
    path = root / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"")


def test_libclang_cpp_alone_is_not_libclang(tmp_path):
    touch(tmp_path, "usr/lib/llvm-14/lib/libclang-cpp.so.14")
    assert "libclang-dev" in missing(tmp_path)


def test_each_library_bindgen_loads_is_enough(tmp_path):
    for i, name in enumerate(["usr/lib/llvm-14/lib/libclang.so.1", "usr/lib/llvm-16/lib/libclang-16.so",
                              "usr/lib/x86_64-linux-gnu/libclang-14.so.14", "usr/lib/llvm-14/lib/libclang.so"]):
        root = tmp_path / str(i)
        touch(root, "usr/lib/llvm-14/lib/libclang-cpp.so.14")
        touch(root, name)
        assert "libclang-dev" not in missing(root), name
