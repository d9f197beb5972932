#!/usr/bin/env python3
"""Runs rostest with a loopback address block of its own, so that two test runs on one machine
(two clones' `make test`, or two engineers) never bind the same emulator address.

    rostest_isolated.py <rostest arguments...>

It takes the first free block 127.77.K.0/24 (K = 1..250) by locking /tmp/pf_tracker_loopback/K.lock
(an flock, released by the kernel when this process ends, even on kill -9), exports
PF_LOOPBACK_NET=127.77.K and runs /usr/bin/rostest with the same arguments. The emulator and
scripts/fleet_launch.py move every simulated 127.0.0.N address into that block (pf_tracker.loopback);
.test files that name an address write it as $(optenv PF_LOOPBACK_NET 127.0.0).N. rostest itself starts
its master on a free port. Registered for every rostest by pf_add_rostest() in CMakeLists.txt.
"""
import errno
import fcntl
import os
import subprocess
import sys

LOCK_DIR = "/tmp/pf_tracker_loopback"
BLOCKS = range(1, 251)


def take_block():
    """Returns (net, open lock file) for the first block no other process holds."""
    os.makedirs(LOCK_DIR, exist_ok=True)
    for k in BLOCKS:
        path = os.path.join(LOCK_DIR, "%d.lock" % k)
        f = open(path, "a")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            f.close()
            if e.errno in (errno.EAGAIN, errno.EACCES):
                continue
            raise
        return "127.77.%d" % k, f
    raise RuntimeError("rostest_isolated: all %d loopback blocks in %s are taken" % (len(BLOCKS), LOCK_DIR))


def main(argv):
    net, lock = take_block()
    env = dict(os.environ, PF_LOOPBACK_NET=net)
    print("rostest_isolated: loopback block %s.0/24" % net, flush=True)
    try:
        return subprocess.call([sys.executable, "/usr/bin/rostest"] + argv, env=env)
    finally:
        lock.close()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
