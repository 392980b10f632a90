"""Starts franka-sim (the FCI simulator from PyPI) for the project's FCI tests.

franka-sim's own command line binds the single-arm server to every interface; the tests want it
on the loopback address and on a port of their own, so this starts its server class with those.
Usage: python franka_sim_server.py PORT [--enforce-comm-constraints]
The FR3 model comes from $FR3_MJCF (`firmware-sim fr3-model --out FILE` writes it).
Motion-limit enforcement is always on: the point of the tests is that the robot checks.
"""

import logging
import sys

from franka_sim import FrankaSimServer


def main() -> None:
    if len(sys.argv) < 2 or not sys.argv[1].isdigit():
        sys.exit("usage: franka_sim_server.py PORT [--enforce-comm-constraints]")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    server = FrankaSimServer(
        host="127.0.0.1",
        port=int(sys.argv[1]),
        enable_gripper=False,
        enforce_motion_limits=True,
        enforce_comm_constraints="--enforce-comm-constraints" in sys.argv[2:],
    )
    try:
        server.start()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
