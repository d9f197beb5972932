#!/usr/bin/env bash
# Screenshot of the pf_tracker GUI of the running stack: test/render/screenshot.sh OUT.png [options]
# (options: see test/render/screenshot.py). Works without a display (private Xvfb). For scripts/demo.sh.
set -euo pipefail
export PATH=/usr/bin:/bin:$PATH   # Debian's python3 with rospy, not a pyenv one
exec /usr/bin/python3 "$(dirname "$0")/screenshot.py" "$@"
