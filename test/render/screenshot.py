#!/usr/bin/env python3
"""Screenshot of the pf_tracker GUI (rviz/pf_tracker.rviz with the control panel) of a RUNNING stack.

    screenshot.py OUT.png [--wait S] [--settle S] [--config FILE] [--width W]

Uses $DISPLAY when set, otherwise a private Xvfb. Starts its own rviz (node /rviz_screenshot, so a
user's rviz is untouched) and, when nobody publishes /visualization/markers, a visualization_node for
the duration. Waits until the panel lists the fleet (at most --wait s, default 30), lets the scene
settle (--settle, default 3 s), captures the screen, optionally scales it to --width pixels, and
exits 0; exits 1 with a reason when there is no master or no GUI came up (the image may still exist)."""
import argparse
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import render_util as ru  # noqa: E402

PKG_DIR = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
RVIZ_NAME = "rviz_screenshot"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--wait", type=float, default=30.0)
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--config", default=os.path.join(PKG_DIR, "rviz", "pf_tracker.rviz"))
    ap.add_argument("--width", type=int, default=0, help="scale the image to this width (0: keep)")
    args = ap.parse_args()

    import rosgraph
    import rospy
    from std_msgs.msg import String

    if not rosgraph.is_master_online():
        print("screenshot: no ROS master at %s; start the stack first" % rosgraph.get_master_uri(), file=sys.stderr)
        return 1
    rospy.init_node("gui_screenshot", anonymous=True, disable_signals=True)
    layout = {}
    rospy.Subscriber(ru.layout_topic(RVIZ_NAME), String, lambda m: layout.__setitem__("msg", m.data))

    xvfb = None
    if os.environ.get("DISPLAY"):
        env = dict(os.environ)
    else:
        xvfb = ru.Xvfb()
        env = xvfb.env()
    log_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(log_dir, exist_ok=True)
    viz = None
    publishers = [t for t, _ in rospy.get_published_topics() if t == "/visualization/markers"]
    if not publishers:
        viz = subprocess.Popen(["rosrun", "pf_tracker", "visualization_node", "__name:=visualization",
                                "_bodies_topic:=/mocap/bodies"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rviz = ru.start_rviz(env, args.config, os.path.join(log_dir, "screenshot_rviz.log"), name=RVIZ_NAME)
    try:
        def ready():
            if "msg" not in layout:
                return False
            lay = ru.Layout(layout["msg"])
            return lay.render_panel is not None and len(lay.drones) > 0
        ok = ru.wait_for(ready, args.wait, 0.2)
        time.sleep(args.settle)
        ru.screenshot(env, args.out)
        if args.width > 0:
            subprocess.run(["convert", args.out, "-resize", "%dx" % args.width, "-strip", args.out], check=True)
        if not ok:
            print("screenshot: rviz came up without drones in the panel within %.0f s; image %s" % (args.wait, args.out),
                  file=sys.stderr)
            return 1
        print("screenshot: %s" % args.out)
        return 0
    finally:
        ru.stop_process(rviz)
        ru.stop_process(viz)
        if xvfb:
            xvfb.stop()


if __name__ == "__main__":
    sys.exit(main())
