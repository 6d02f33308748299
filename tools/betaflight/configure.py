#!/usr/bin/env python3
"""Configure a Betaflight SITL binary through its CLI and save the result as an eeprom.bin.

Usage: configure.py BINARY CLI_FILE OUT_EEPROM

Starts BINARY (stock clock) in a temporary working directory with a free port offset
(QUADFMU_SITL_PORT_OFFSET, from tools/betaflight/lockstep.patch), connects to UART1 over TCP
(5761 + offset), enters the CLI with '#', sends each line of CLI_FILE (blank lines and '#'
comments skipped), fails if the CLI answers a line with an error, sends `save` (the SITL
writes eeprom.bin into its working directory and exits) and copies eeprom.bin to OUT_EEPROM.
Python 3 standard library only.
"""

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time

CONNECT_TIMEOUT = 60.0  # s until the SITL accepts the TCP connection
ANSWER_TIMEOUT = 10.0  # s for the CLI to answer one line
EXIT_TIMEOUT = 30.0  # s for the SITL to exit after `save`
PROMPT = b"\r\n# "
ERRORS = (b"###ERROR", b"Invalid", b"ERROR IN", b"Parse error")


class ConfigureError(Exception):
    pass


def port_is_free(port):
    for kind in (socket.SOCK_STREAM, socket.SOCK_DGRAM):
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                return False
    return True


def free_offset():
    """A port offset whose TCP 5761..5768 and UDP 9001..9004 ports are all free now."""
    import random

    rng = random.Random()
    for _ in range(200):
        offset = rng.randrange(1000, 50000, 10)
        ports = [5760 + k + offset for k in range(1, 9)] + [9000 + k + offset for k in range(1, 5)]
        if all(port_is_free(p) for p in ports):
            return offset
    raise ConfigureError("no free port offset found")


def read_cli_lines(path):
    lines = []
    with open(path, encoding="utf-8") as f:
        for raw in f:
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            if line.lower() in ("save", "exit"):
                continue  # configure.py saves at the end
            lines.append(line)
    return lines


class Cli:
    def __init__(self, sock, proc):
        self.sock = sock
        self.proc = proc
        self.buf = b""

    def read_until(self, marker, timeout, what):
        deadline = time.monotonic() + timeout
        while marker not in self.buf:
            if self.proc.poll() is not None:
                raise ConfigureError(f"the SITL exited (code {self.proc.returncode}) while waiting for {what}")
            left = deadline - time.monotonic()
            if left <= 0:
                raise ConfigureError(f"no answer from the CLI within {timeout:.0f} s for {what}; got {self.buf[-400:]!r}")
            self.sock.settimeout(min(left, 0.5))
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            if not data:
                raise ConfigureError(f"the SITL closed the connection while waiting for {what}")
            self.buf += data
        i = self.buf.index(marker) + len(marker)
        out, self.buf = self.buf[:i], self.buf[i:]
        return out

    def enter(self):
        # '#' alone in its read enters the CLI (any further byte in the same read cancels).
        self.sock.sendall(b"#")
        return self.read_until(PROMPT, ANSWER_TIMEOUT, "the CLI prompt")

    def command(self, line):
        self.sock.sendall(line.encode("ascii") + b"\r\n")
        answer = self.read_until(PROMPT, ANSWER_TIMEOUT, repr(line))
        for err in ERRORS:
            if err in answer:
                text = answer.decode(errors="replace").strip()
                raise ConfigureError(f"the CLI rejected {line!r}: {text}")
        return answer


def connect(port, proc, timeout):
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise ConfigureError(f"the SITL exited (code {proc.returncode}) before accepting TCP {port}")
        try:
            return socket.create_connection(("127.0.0.1", port), timeout=1.0)
        except OSError as e:
            last = e
            time.sleep(0.2)
    raise ConfigureError(f"the SITL did not accept a TCP connection on port {port} within {timeout:.0f} s ({last})")


def configure(binary, cli_file, out_eeprom):
    binary = os.path.abspath(binary)
    lines = read_cli_lines(cli_file)
    workdir = tempfile.mkdtemp(prefix="quadfmu-bf-configure-")
    proc = None
    sock = None
    try:
        offset = free_offset()
        env = dict(os.environ)
        env.pop("QUADFMU_LOCKSTEP", None)
        env["QUADFMU_SITL_PORT_OFFSET"] = str(offset)
        log = open(os.path.join(workdir, "sitl.log"), "wb")
        proc = subprocess.Popen([binary], cwd=workdir, env=env, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL)
        sock = connect(5761 + offset, proc, CONNECT_TIMEOUT)
        cli = Cli(sock, proc)
        cli.enter()
        for line in lines:
            cli.command(line)
        sock.sendall(b"save\r\n")
        try:
            proc.wait(timeout=EXIT_TIMEOUT)
        except subprocess.TimeoutExpired:
            raise ConfigureError(f"the SITL did not exit within {EXIT_TIMEOUT:.0f} s after `save`")
        eeprom = os.path.join(workdir, "eeprom.bin")
        if not os.path.isfile(eeprom) or os.path.getsize(eeprom) != 32768:
            raise ConfigureError(f"the SITL did not write a 32 KiB {eeprom}")
        tmp = out_eeprom + ".tmp"
        shutil.copyfile(eeprom, tmp)
        os.replace(tmp, out_eeprom)
        print(f"configure.py: {len(lines)} CLI lines applied, wrote {out_eeprom}")
    except BaseException:
        logpath = os.path.join(workdir, "sitl.log")
        if os.path.exists(logpath):
            with open(logpath, "rb") as f:
                tail = f.read()[-2000:].decode(errors="replace")
            sys.stderr.write(f"--- SITL output (tail) ---\n{tail}\n")
        raise
    finally:
        if sock is not None:
            sock.close()
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        shutil.rmtree(workdir, ignore_errors=True)


def main(argv):
    if len(argv) != 4:
        sys.stderr.write(__doc__)
        return 2
    try:
        configure(argv[1], argv[2], argv[3])
    except ConfigureError as e:
        sys.stderr.write(f"configure.py: error: {e}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
