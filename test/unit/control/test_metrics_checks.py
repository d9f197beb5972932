"""metrics_node.py's judgement on synthetic ground truth, without flying or a master: every check fails
when it should (and names why), per-drone geofence boxes, check precedence, a still target fails a
tracking experiment, the true yaw error. Run by pf_add_python_test() (catkin run_tests)."""
import math
import os
import sys
import unittest
from unittest import mock

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "scripts"))
import metrics_node as mn  # noqa: E402

CFG = {"name": "t", "kind": "tracking", "duration_s": 10.0, "standoff_m": 1.0, "settle_band_m": 0.05,
       "reached_band_m": 0.1, "skip_s": 2.0}
BOX = {"min": [-5.0, 1.0, 0.0], "max": [5.0, 9.0, 2.8]}


class FakeRecorder:
    """What DroneRecorder holds after a run: truth samples, the target's truth path, estimate errors."""

    def __init__(self, samples, target_path, estimate_err=(), spec=None):
        self.samples = samples
        self.target_path = target_path
        self.estimate_err = list(estimate_err)
        self.spec = spec or {"drone": "d", "target": "p", "mapping": "model", "geofence": BOX, "checks": {}}
        self.ident = None  # identification fields seen in TRACK (none in these runs)
        self.identification_flight = {"duration_s": 5.0, "identified": True}  # the flight before TRACK


def sample(t, x, y, tx, ty, yaw_err=0.0, mode=3):
    return (t, x, y, 1.0, tx, ty, 1.0, float("nan"), float("nan"), yaw_err, float("inf"), mode)


def tracking_run(offset_m=0.05, moving=True, yaw_err=0.02, y=5.0):
    """A drone 1 m + offset behind a target walking along x at 0.5 m/s (or standing)."""
    samples, path = [], []
    for k in range(1000):
        t = 0.01 * k
        tx = 0.5 * t if moving else 0.0
        samples.append(sample(t, tx - 1.0 - offset_m, y, tx, y, yaw_err))
        path.append((t, tx, y, 1.0))
    return samples, path


class MetricsChecks(unittest.TestCase):
    def metrics(self, samples, path, **kw):
        return mn.compute_metrics(FakeRecorder(samples, path, **kw), CFG)

    def test_a_good_run_passes_every_check(self):
        m = self.metrics(*tracking_run(), estimate_err=[(0.0, 0.001, 0.02)] * 10)
        checks = {"min_target_distance_m": 0.5, "geofence": True, "min_target_path_m": 4.0, "max_target_path_m": 6.0,
                  "max_tracking_rms_m": 0.15, "max_yaw_rms_deg": 10.0, "max_estimate_position_rms_m": 0.05}
        self.assertEqual(mn.failures(m, checks), [])
        self.assertAlmostEqual(m["target_path_m"], 0.5 * 9.99, places=6)
        self.assertAlmostEqual(m["tracking_rms_m"], 0.05, places=6)

    def test_each_bound_fails_when_exceeded(self):
        m = self.metrics(*tracking_run(offset_m=0.3, yaw_err=0.3), estimate_err=[(0.0, 0.1, 0.5)] * 10)
        cases = {"max_tracking_rms_m": (0.15, "tracking RMS"), "max_yaw_rms_deg": (10.0, "yaw RMS"),
                 "max_estimate_position_rms_m": (0.05, "estimate position"),
                 "max_estimate_velocity_rms_mps": (0.1, "estimate velocity"),
                 "min_target_distance_m": (1.4, "too close to the target"), "reached": (True, "goal not reached"),
                 "max_settling_time_s": (3.0, "settling time never")}
        for key, (bound, words) in cases.items():
            f = mn.failures(m, {key: bound, "min_target_path_m": 1.0})
            self.assertEqual(len(f), 1, "%s: %s" % (key, f))
            self.assertIn(words, f[0])

    def test_a_target_that_never_started_fails_and_tracking_is_not_judged(self):
        m = self.metrics(*tracking_run(moving=False))
        f = mn.failures(m, {"min_target_path_m": 4.0, "max_tracking_rms_m": 0.15})
        self.assertEqual(len(f), 1, f)
        self.assertIn("did not move as configured", f[0])
        f = mn.failures(self.metrics(*tracking_run()), {"max_target_path_m": 2.0})
        self.assertIn("not the configured trajectory", f[0])

    def test_geofence_is_the_drones_own_box(self):
        # y = 0.5 lies inside a box spanning both scene copies but outside this drone's own box.
        m = self.metrics(*tracking_run(y=0.5))
        f = mn.failures(m, {"geofence": True})
        self.assertEqual(len(f), 1, f)
        self.assertIn("left its geofence in y", f[0])
        self.assertEqual(mn.drone_geofence({"controller": {"geofence": BOX}}, {"geofence": {"min": [0] * 3, "max": [1] * 3}}), BOX)
        self.assertEqual(mn.drone_geofence({}, {"geofence": BOX}), BOX)
        self.assertIsNone(mn.drone_geofence({}, {}))

    def test_identification_flight_is_reported(self):
        m = self.metrics(*tracking_run())
        self.assertEqual(m["identification_flight"], {"duration_s": 5.0, "identified": True})

    def test_recommended_tilt_limit_is_checked_against_its_range(self):
        rec = FakeRecorder(*tracking_run())
        m = mn.compute_metrics(rec, CFG)
        self.assertIn("no identification", mn.failures(m, {"recommended_euler_angle_max_rad": [0.41, 0.48]})[0])
        rec.ident_from_s = 0.5
        rec.ident = {"valid": True, "in_use": True, "updates": 20, "drag_per_s": 0.41, "thrust_speed_mps": 12.5,
                     "confidence": 0.8, "recommended_euler_angle_max_rad": 0.44}
        with mock.patch.object(mn.rospy, "get_param", return_value={}):  # ~plant_truth: none, no master
            m = mn.compute_metrics(rec, CFG)
        self.assertEqual(mn.failures(m, {"recommended_euler_angle_max_rad": [0.41, 0.48]}), [])
        f = mn.failures(m, {"recommended_euler_angle_max_rad": [0.2, 0.25]})
        self.assertEqual(len(f), 1, f)
        self.assertIn("recommended euler_angle_max 0.440 rad outside", f[0])

    def test_the_tilt_limit_flown_in_track_is_checked_against_its_range(self):
        rec = FakeRecorder(*tracking_run())
        rec.ident_from_s = 0.5
        rec.ident = {"valid": True, "in_use": True, "updates": 20, "drag_per_s": 0.41, "thrust_speed_mps": 12.5,
                     "confidence": 0.8, "recommended_euler_angle_max_rad": 0.44, "euler_angle_max_rad": 0.21}
        with mock.patch.object(mn.rospy, "get_param", return_value={}):
            m = mn.compute_metrics(rec, CFG)
        f = mn.failures(m, {"euler_angle_max_rad": [0.41, 0.48]})
        self.assertEqual(len(f), 1, f)
        self.assertIn("tilt limit in TRACK 0.210 rad outside", f[0])
        rec.ident["euler_angle_max_rad"] = 0.44
        with mock.patch.object(mn.rospy, "get_param", return_value={}):
            m = mn.compute_metrics(rec, CFG)
        self.assertEqual(mn.failures(m, {"euler_angle_max_rad": [0.41, 0.48]}), [])

    def test_the_identified_constants_and_their_product_are_checked_against_the_plant(self):
        rec = FakeRecorder(*tracking_run())
        rec.ident_from_s = 0.5
        # c1 -8.6 %, c2 +10.5 %, product +0.9 % (a CI run of the identification rostest, session 8)
        rec.ident = {"valid": True, "in_use": True, "updates": 60, "drag_per_s": 0.3708, "thrust_speed_mps": 25.57,
                     "confidence": 0.77}
        truth = {"drag_per_s": 0.406, "thrust_speed_mps": 23.14}
        with mock.patch.object(mn.rospy, "get_param", return_value=truth):
            m = mn.compute_metrics(rec, CFG)
        self.assertAlmostEqual(m["ident"]["product_error"], 0.0093, places=3)
        self.assertEqual(mn.failures(m, {"max_ident_error": 0.15, "max_ident_product_error": 0.05}), [])
        f = mn.failures(m, {"max_ident_error": 0.1, "max_ident_product_error": 0.005})
        self.assertEqual(len(f), 2, f)
        self.assertIn("c2 25.57 (true 23.14): error > 10 %", f[0])
        self.assertIn("c1 c2 9.48 (true 9.39): error > 0.5 %", f[1])
        with mock.patch.object(mn.rospy, "get_param", return_value={}):  # no ~plant_truth: named
            m = mn.compute_metrics(rec, CFG)
        self.assertIn("plant_truth missing", mn.failures(m, {"max_ident_product_error": 0.05})[0])

    def test_identification_flight_duration_comes_from_the_controller_states(self):
        self.assertEqual(mn.flight_duration_s(None, None, 10.0), 0.0, "never flew")
        self.assertAlmostEqual(mn.flight_duration_s(2.0, 7.6, 10.0), 5.6)
        self.assertAlmostEqual(mn.flight_duration_s(2.0, None, 10.0), 8.0, msg="still flying: until now")

    def test_static_settling_and_overshoot(self):
        # Approach from 4 m, overshoot to 0.9 m, settle at 1.0 m after t = 5 s.
        samples = []
        for k in range(1000):
            t = 0.01 * k
            d = 4.0 - 0.75 * t if t < 4.0 else (0.9 if t < 5.0 else 1.0)
            samples.append(sample(t, -d, 5.0, 0.0, 5.0))
        m = self.metrics(samples, [(0.0, 0.0, 5.0, 1.0)])
        self.assertAlmostEqual(m["overshoot_m"], 0.1, places=6)
        self.assertAlmostEqual(m["settling_time_s"], 4.99, places=6)
        self.assertEqual(mn.failures(m, {"max_settling_time_s": 5.0, "max_overshoot_m": 0.15}), [])
        f = mn.failures(m, {"max_settling_time_s": 3.0, "max_overshoot_m": 0.05})
        self.assertEqual(len(f), 2, f)

    def test_obstacle_distance_and_nan_fail(self):
        m = self.metrics(*tracking_run())
        m["min_obstacle_distance_m"] = 0.8
        self.assertIn("too close to the obstacle", mn.failures(m, {"min_obstacle_distance_m": 1.0})[0])
        m["min_obstacle_distance_m"] = float("nan")  # no obstacle truth seen: not a pass
        self.assertEqual(len(mn.failures(m, {"min_obstacle_distance_m": 1.0})), 1)

    def test_check_precedence(self):
        e = {"checks": {"max_tracking_rms_m": 0.5, "geofence": True},
             "mapping_checks": {"model": {"max_tracking_rms_m": 0.15}},
             "drone_checks": {"d2": {"max_tracking_rms_m": 0.2}}}
        self.assertEqual(mn.merged_checks(e, "d1", "model"), {"max_tracking_rms_m": 0.15, "geofence": True})
        self.assertEqual(mn.merged_checks(e, "d1", "paper")["max_tracking_rms_m"], 0.5)
        self.assertEqual(mn.merged_checks(e, "d2", "model")["max_tracking_rms_m"], 0.2)
        self.assertEqual(mn.merged_checks(e, "d2", "model", {"model": {"max_tracking_rms_m": 0.3}})["max_tracking_rms_m"], 0.3)

    def test_true_yaw_helpers(self):
        class Q:
            def __init__(self, yaw):
                self.x = self.y = 0.0
                self.z, self.w = math.sin(yaw / 2), math.cos(yaw / 2)
        self.assertAlmostEqual(mn.yaw_of(Q(2.5)), 2.5, places=9)
        self.assertAlmostEqual(mn.wrap(3 * math.pi / 2), -math.pi / 2, places=9)


if __name__ == "__main__":
    unittest.main()
