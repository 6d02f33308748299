"""Times the Python masters on an SSP, for `quadfmu bench`: prints JSON wall times.

    python -m evaluation.bench_python SYSTEM.ssp [--repeat N]
"""

import json
import sys
import time

from . import masters


def best_of(runner, ssp, repeat):
    best = float("inf")
    for _ in range(repeat):
        started = time.perf_counter()
        runner(ssp)
        best = min(best, time.perf_counter() - started)
    return best


def main():
    ssp = sys.argv[1]
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 1
    runners = {"fmpy_loop": masters.feedthrough_loop, "fmpy_ssp": masters.fmpy_ssp}
    result = {name: best_of(run, ssp, repeat) for name, run in runners.items()}
    print(json.dumps(result))


if __name__ == "__main__":
    main()
