"""Waiting for drones to come to rest before an experiment starts (used by metrics_node.py and
scenario_check.py). After the identification flight a drone flies back to its hover point from up to
~1.3 m away; TRACK started before it is back would fly an experiment from a moving start."""
import rospy


def wait_until_at_rest(speeds, speed_mps=0.1, hold_s=1.0, timeout_s=8.0, poll_s=0.05):
    """Polls speeds() (the drones' current true horizontal speeds [m/s]; inf for one not seen yet)
    until every one has stayed below speed_mps for hold_s, at most timeout_s. Returns (time waited [s],
    the speeds last seen [m/s]): a wait that ran out says which drone did not come to rest."""
    start = rospy.get_time()
    still_since = None
    last = []
    while not rospy.is_shutdown() and rospy.get_time() - start < timeout_s:
        now = rospy.get_time()
        last = speeds()
        if max(last or [float("inf")]) < speed_mps:
            still_since = now if still_since is None else still_since
            if now - still_since >= hold_s:
                break
        else:
            still_since = None
        rospy.sleep(poll_s)
    return rospy.get_time() - start, last
