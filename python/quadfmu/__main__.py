"""`quadfmu` (and `python -m quadfmu`): the command line, from the installed package."""

import os
import sys

from . import _native, fmu, ssp


def main() -> None:
    # Outside a checkout the command line finds the seed scenario and the stock
    # Quadrotor here, in the package.
    os.environ.setdefault("QUADFMU_SSP", ssp("CircleTracking"))
    os.environ.setdefault("QUADFMU_QUADROTOR", fmu("Quadrotor"))
    sys.exit(_native.main(["quadfmu", *sys.argv[1:]]))


if __name__ == "__main__":
    main()
