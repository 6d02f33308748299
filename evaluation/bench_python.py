"""Times the Python masters on an SSP, for `quadfmu bench`: prints JSON, in seconds.

    python -m evaluation.bench_python SYSTEM.ssp [--repeat N]

The plain fmpy loop reports its phases as quadfmu's bench times its own: `load`
(unpacking the system and its FMUs, instantiating them) and `run` (initializing and
stepping). fmpy.ssp.simulate_ssp does both in one call: only its `total`.
"""

import json
import sys
import time

from . import masters


def best_loop(ssp, repeat):
    best = None
    for _ in range(repeat):
        phases = {}
        masters.feedthrough_loop(ssp, phases=phases)
        phases["total"] = phases["load"] + phases["run"]
        if best is None or phases["total"] < best["total"]:
            best = phases
    return best


def best_ssp(ssp, repeat):
    best = float("inf")
    for _ in range(repeat):
        started = time.perf_counter()
        masters.fmpy_ssp(ssp)
        best = min(best, time.perf_counter() - started)
    return {"total": best}


def main():
    ssp = sys.argv[1]
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 1
    print(json.dumps({"fmpy_loop": best_loop(ssp, repeat), "fmpy_ssp": best_ssp(ssp, repeat)}))


if __name__ == "__main__":
    main()
