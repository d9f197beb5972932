#!/usr/bin/env python3
"""Offscreen GUI test: rviz with pf_tracker.rviz on a private Xvfb display, against the stack the
.test file starts (a fake fleet, or the full stack). From screenshots it checks that drones, target,
obstacle and the control panel are drawn where they should be (world points projected with the camera
the panel reports); then it presses the panel's buttons with xdotool and checks the drone through
/<drone>/controller/state and /<drone>/odom: Takeoff -> HOVER and airborne, Track -> TRACK and at the
standoff distance, Ctrl+H -> HOVER, a refused fleet command shows the controller's reason, and
Emergency on the second drone turns into Reset, which clears it.

Parameters (private): ~drone (default drone1), ~other_drone ("" = none), ~target [x, y, z] (static
target position; "" = read it from ~target_odom), ~obstacle [x, y, z] ("" = skip), ~standoff_m (1.0),
~takeoff_timeout_s, ~track_timeout_s, ~artifacts_dir (default $ROS_HOME/render),
~other_service_delay_s (the fake fleet answers other_drone's calls this late: checks the panel stays live).
Screenshots are kept in artifacts_dir as <test>_*.png."""
import math
import os
import sys
import threading
import time
import unittest

import rospy
from nav_msgs.msg import Odometry
from pf_tracker.msg import BodyArray, BodyState, ControllerState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import render_util as ru  # noqa: E402
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import junit_unittest  # noqa: E402  records skips and fixture errors truthfully

PKG_DIR = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
# The scene's colours (src/core/viz/viz_geometry.cpp); the test's oracle, kept here on purpose.
DRONE_COLOURS = [(0.10, 0.35, 1.00), (0.60, 0.20, 0.95), (0.00, 0.80, 0.85), (0.95, 0.30, 0.75), (0.95, 0.85, 0.10)]
TARGET_COLOUR = (0.10, 0.80, 0.10)
OBSTACLE_COLOUR = (0.90, 0.30, 0.10)
# A marker is "drawn at" a point when this fraction of a small disc around its projection has its hue;
# trails and arrows (thin lines) crossing the disc stay well below it.
MIN_FRACTION = 0.3
SEARCH_RADIUS_PX = 10  # drones and obstacles are larger than this on screen
TARGET_RADIUS_PX = 3   # the target (and its drag handle) is about 10 px wide


class Watch:
    """Latest message per topic, filled by rospy threads."""

    def __init__(self):
        self.lock = threading.Lock()
        self.data = {}

    def cb(self, key):
        def store(msg):
            with self.lock:
                self.data[key] = msg
                if key.endswith("/odom"):
                    p = msg.pose.pose.position
                    self.data.setdefault(key + "/history", []).append((p.x, p.y, p.z))
        return store

    def get(self, key):
        with self.lock:
            return self.data.get(key)


class RenderPanelTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("render_panel_test")
        cls.name = rospy.get_param("~test_name", "render_panel")
        cls.drone = rospy.get_param("~drone", "drone1")
        cls.other = rospy.get_param("~other_drone", "")
        cls.other_delay_s = rospy.get_param("~other_service_delay_s", 0.0)
        cls.standoff_m = rospy.get_param("~standoff_m", 1.0)
        cls.target = rospy.get_param("~target", "")
        cls.target_name = rospy.get_param("~target_name", "target1")
        cls.obstacle = rospy.get_param("~obstacle", "")
        cls.takeoff_timeout_s = rospy.get_param("~takeoff_timeout_s", 20.0)
        cls.track_timeout_s = rospy.get_param("~track_timeout_s", 25.0)
        ros_home = os.environ.get("ROS_HOME", os.path.expanduser("~/.ros"))
        cls.artifacts = rospy.get_param("~artifacts_dir", os.path.join(ros_home, "render"))
        os.makedirs(cls.artifacts, exist_ok=True)
        cls.watch = Watch()
        cls.subs = [rospy.Subscriber(ru.LAYOUT_TOPIC, String, cls.watch.cb("layout")),
                    rospy.Subscriber("/mocap/bodies", BodyArray, cls.watch.cb("bodies")),
                    rospy.Subscriber("/visualization/markers", MarkerArray, cls.watch.cb("markers"))]
        for d in [cls.drone] + ([cls.other] if cls.other else []):
            cls.subs.append(rospy.Subscriber("/%s/controller/state" % d, ControllerState, cls.watch.cb(d + "/state")))
            cls.subs.append(rospy.Subscriber("/%s/odom" % d, Odometry, cls.watch.cb(d + "/odom")))
        cls.xvfb = ru.Xvfb()
        cls.env = cls.xvfb.env()
        config = rospy.get_param("~config", os.path.join(PKG_DIR, "rviz", "pf_tracker.rviz"))
        cls.rviz = ru.start_rviz(cls.env, config, os.path.join(cls.artifacts, cls.name + "_rviz.log"))

    @classmethod
    def tearDownClass(cls):
        ru.stop_process(cls.rviz)
        cls.xvfb.stop()

    # -- helpers ---------------------------------------------------------------------------------
    def layout(self):
        msg = self.watch.get("layout")
        return ru.Layout(msg.data) if msg else None

    def wait_layout(self, predicate, timeout_s, what):
        def check():
            lay = self.layout()
            return lay if lay is not None and predicate(lay) else None
        lay = ru.wait_for(check, timeout_s)
        self.assertIsNotNone(lay, "timed out waiting for the panel: %s (last layout: %s)" % (
            what, self.watch.get("layout").data[:600] if self.watch.get("layout") else "none"))
        return lay

    def mode(self, drone):
        s = self.watch.get(drone + "/state")
        return s.mode if s else None

    def position(self, drone):
        o = self.watch.get(drone + "/odom")
        return None if o is None else (o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z)

    def target_position(self):
        if self.target:
            return tuple(self.target)
        bodies = self.watch.get("bodies")
        for b in bodies.bodies if bodies else []:
            if b.role == BodyState.ROLE_TARGET and b.name == self.target_name:
                return (b.pose.position.x, b.pose.position.y, b.pose.position.z)
        return None

    def press(self, button):
        lay = self.wait_layout(lambda l: button in l.buttons and l.button(button)[2], 10.0, button + " enabled")
        x, y, _, _ = lay.button(button)
        ru.click(self.env, x, y)

    def shot(self, tag):
        time.sleep(0.5)  # at least one marker update and a redraw after the last change
        path = os.path.join(self.artifacts, "%s_%s.png" % (self.name, tag))
        image = ru.screenshot(self.env, path)
        layout = self.watch.get("layout")
        if layout is not None:  # kept beside the image: the pixel checks can be redone from both
            with open(path[:-4] + "_layout.json", "w") as f:
                f.write(layout.data)
        rospy.loginfo("screenshot %s", path)
        return image, path

    def assert_colour_at(self, image, path, lay, p_W, rgb, what, radius_px=SEARCH_RADIUS_PX):
        xy = lay.project(p_W)
        self.assertIsNotNone(xy, "%s at %s projects outside the 3D view" % (what, p_W))
        frac = ru.colour_fraction_near(image, rgb, xy, radius_px)
        self.assertGreater(frac, MIN_FRACTION, "%s not drawn at pixel (%.0f, %.0f) (world %s): %.3f of the pixels "
                           "have its colour; see %s" % (what, xy[0], xy[1], p_W, frac, path))
        return xy

    def assert_no_colour_at(self, image, path, lay, p_W, rgb, what, radius_px=SEARCH_RADIUS_PX):
        xy = lay.project(p_W)
        if xy is None:
            return
        frac = ru.colour_fraction_near(image, rgb, xy, radius_px)
        self.assertLess(frac, MIN_FRACTION, "%s unexpectedly drawn at (%.0f, %.0f) (world %s); see %s" % (
            what, xy[0], xy[1], p_W, path))

    # -- the test --------------------------------------------------------------------------------
    def test_1_scene_and_buttons(self):
        drone, other = self.drone, self.other
        takeoff, track = "pf_takeoff_" + drone, "pf_track_" + drone
        # 1. The panel found the fleet and disables what the mode machine would refuse. Takeoff is
        # enabled once the drone's link and own state are up: right after the first LANDED state it may
        # still be disabled (the controller would refuse "no navdata from the drone"; a CI run listed the
        # drone LANDED before its link), so the wait includes it.
        lay = self.wait_layout(lambda l: drone in l.drones and l.drones[drone][0] == "LANDED" and
                               (not other or other in l.drones) and takeoff in l.buttons and l.button(takeoff)[2] and
                               l.render_panel and l.view_projection is not None, 40.0,
                               "fleet listed, LANDED, Takeoff enabled for the landed drone")
        self.assertFalse(lay.button(track)[2], "Track must be disabled for a landed drone")
        self.assertFalse(lay.button("pf_land_" + drone)[2], "Land must be disabled for a landed drone")
        p0 = ru.wait_for(lambda: self.position(drone), 10.0)
        self.assertIsNotNone(p0, "no odometry from " + drone)
        target = ru.wait_for(self.target_position, 10.0)
        self.assertIsNotNone(target, "target position unknown")

        # 2. The scene is drawn where the world says (once the marker publisher has every drone).
        def drawn():
            markers = self.watch.get("markers")
            spaces = {m.ns for m in markers.markers} if markers else set()
            return all(d + "/body" in spaces for d in [drone] + ([other] if other else []))
        self.assertTrue(ru.wait_for(drawn, 15.0), "no body markers for every drone on /visualization/markers")
        image, path = self.shot("1_landed")
        # Project with the layout of the moment of the shot (the one saved beside it), not the one of
        # the first LANDED: the view's geometry can still change meanwhile (the panel's columns fill as
        # the states arrive); on a loaded machine the early projection put drone1 27 px off its body.
        lay = self.layout()
        index = lay.drones[drone][4]
        self.assert_colour_at(image, path, lay, p0, DRONE_COLOURS[index], drone + " body")
        self.assert_colour_at(image, path, lay, target, TARGET_COLOUR, "target", TARGET_RADIUS_PX)
        self.assert_no_colour_at(image, path, lay, target, DRONE_COLOURS[index], drone + " colour at the target",
                                 TARGET_RADIUS_PX)
        if self.obstacle:
            self.assert_colour_at(image, path, lay, self.obstacle, OBSTACLE_COLOUR, "obstacle")
        # The standoff circle: a thin line through the point standoff_m beside the target, none halfway.
        on_circle = (target[0], target[1] - self.standoff_m, target[2])
        inside = (target[0], target[1] - 0.5 * self.standoff_m, target[2])
        xy_on, xy_in = lay.project(on_circle), lay.project(inside)
        self.assertIsNotNone(xy_on, "standoff circle outside the view")
        n_on = ru.colour_count_near(image, TARGET_COLOUR, xy_on, 4)
        n_in = ru.colour_count_near(image, TARGET_COLOUR, xy_in, 4)
        self.assertGreaterEqual(n_on, 3, "standoff circle not drawn at (%.0f, %.0f); see %s" % (xy_on[0], xy_on[1], path))
        self.assertLess(n_in, 3, "target colour inside the standoff circle at (%.0f, %.0f); see %s" % (
            xy_in[0], xy_in[1], path))
        if other:
            po = ru.wait_for(lambda: self.position(other), 5.0)
            self.assert_colour_at(image, path, lay, po, DRONE_COLOURS[lay.drones[other][4]], other + " body")
        # The panel is drawn: its light background and the 3D view's dark one where the layout says.
        px, py, pw, ph = lay.raw["panel"]
        panel_patch = image[py + 5:py + ph - 5, px + 5:px + pw - 5]
        self.assertGreater(panel_patch.mean(), 150, "control panel area is not drawn (mean %.0f)" % panel_patch.mean())
        rx, ry, rw, rh = lay.render_panel
        self.assertLess(image[ry:ry + 40, rx:rx + rw].mean(), 100, "3D view background not where expected")
        bx, by, _, _ = lay.button(takeoff)
        self.assertFalse(rx <= bx < rx + rw and ry <= by < ry + rh, "panel buttons overlap the 3D view")

        # 3. Takeoff from the panel: the drone climbs and hovers.
        self.press(takeoff)
        ok = ru.wait_for(lambda: self.mode(drone) == ControllerState.HOVER and self.position(drone)[2] > 0.5,
                         self.takeoff_timeout_s)
        self.assertTrue(ok, "%s did not take off: mode %s, position %s" % (drone, self.mode(drone), self.position(drone)))
        # HOVER, or "HOVER (identifying)" while the drone flies its identification manoeuvre after takeoff.
        lay = self.wait_layout(lambda l: l.drones[drone][0] in ("HOVER", "HOVER (identifying)") and l.button(track)[2],
                               5.0, "HOVER shown, Track enabled")
        self.assertFalse(lay.button(takeoff)[2], "Takeoff must be disabled in HOVER")

        # 4. Track from the panel: the drone reaches the standoff circle around the target.
        self.press(track)
        def at_standoff():
            p, t = self.position(drone), self.target_position()
            if self.mode(drone) != ControllerState.TRACK or p is None or t is None:
                return False
            return abs(math.hypot(p[0] - t[0], p[1] - t[1]) - self.standoff_m) < 0.25
        ok = ru.wait_for(at_standoff, self.track_timeout_s)
        p, t = self.position(drone), self.target_position()
        self.assertTrue(ok, "%s did not track: mode %s, position %s, target %s" % (drone, self.mode(drone), p, t))
        image, path = self.shot("2_tracking")
        lay = self.layout()
        self.assert_colour_at(image, path, lay, p, DRONE_COLOURS[index], drone + " body while tracking")
        if math.dist(p[:2], p0[:2]) > 1.0:
            self.assert_no_colour_at(image, path, lay, p0, DRONE_COLOURS[index], drone + " at its old place")
        # The trail: a thin line in the drone's colour through a flown point away from both ends.
        with self.watch.lock:
            history = list(self.watch.data.get(drone + "/odom/history", []))
        middle = [q for q in history if q[2] > 0.5 and math.dist(q, p) > 0.8 and math.dist(q[:2], p0[:2]) > 0.8]
        if middle:
            q = middle[len(middle) // 2]
            xy = lay.project(q)
            n = ru.colour_count_near(image, DRONE_COLOURS[index], xy, 4) if xy else 0
            self.assertGreaterEqual(n, 3, "trail of %s not drawn through %s (pixel %s); see %s" % (drone, q, xy, path))

        # 5. Ctrl+H: hover all.
        ru.key(self.env, "ctrl+h")
        ok = ru.wait_for(lambda: self.mode(drone) == ControllerState.HOVER, 10.0)
        self.assertTrue(ok, "Ctrl+H did not bring %s to HOVER (mode %s)" % (drone, self.mode(drone)))

        # 6. The "all" Hover button: accepted by the tracking drone, refused by the landed one, whose
        #    reason the panel shows.
        if other:
            self.press(track)
            self.assertTrue(ru.wait_for(lambda: self.mode(drone) == ControllerState.TRACK, 10.0), "Track again")
            self.press("pf_hover_all")
            lay = self.wait_layout(lambda l: "refused" in l.status and other in l.status, 10.0, "refusal shown")
            self.assertIn("LANDED", lay.status)
            self.assertTrue(ru.wait_for(lambda: self.mode(drone) == ControllerState.HOVER, 10.0), "Hover all")

        self.shot("3_hover_all")

    def test_2_emergency_reset(self):
        """Emergency on the (landed) second drone turns its fifth button into Reset, which clears it."""
        other = self.other
        if not other:
            self.skipTest("needs ~other_drone")
        emergency = "pf_emergency_" + other
        self.wait_layout(lambda l: other in l.drones and l.drones[other][0] == "LANDED", 20.0, other + " LANDED")
        self.press(emergency)
        self.assertTrue(ru.wait_for(lambda: self.mode(other) == ControllerState.EMERGENCY, 10.0),
                        "%s not in EMERGENCY (mode %s)" % (other, self.mode(other)))
        self.wait_layout(lambda l: l.button(emergency)[3] == "Reset" and l.button(emergency)[2], 5.0,
                         "Reset offered in EMERGENCY")
        self.shot("4_emergency")
        self.press(emergency)
        if self.other_delay_s > 0:
            # The drone answers late: the panel must keep running (its timer publishes the layout with
            # the call in flight) instead of freezing in the service call.
            lay = self.wait_layout(lambda l: l.raw.get("calls_in_flight", 0) >= 1, 0.8 * self.other_delay_s,
                                   "panel alive during a slow service call")
            self.assertIn("RESET ...", lay.status)
        # LANDED must hold, not just flicker: the drone's own emergency flag clears a moment later.
        ok = ru.wait_for(lambda: self.mode(other) == ControllerState.LANDED, 10.0)
        time.sleep(1.0)
        self.assertTrue(ok and self.mode(other) == ControllerState.LANDED,
                        "Reset did not clear %s's EMERGENCY (mode %s, panel: %s)" % (
                            other, self.mode(other), self.layout().status))
        lay = self.wait_layout(lambda l: l.button(emergency)[3] == "Emergency", 5.0, "Emergency offered again")
        self.assertTrue(lay.button("pf_takeoff_" + other)[2], "Takeoff must be enabled again after Reset")


if __name__ == "__main__":
    junit_unittest.rosrun("pf_tracker", "render_panel", RenderPanelTest, sys.argv)
