#!/usr/bin/env python3
"""A stand-in fleet for the render tests: the topics and services the GUI uses, nothing else.

For each drone in ~drones it publishes /<drone>/odom, /<drone>/controller/state and /<drone>/obstacles,
and serves /<drone>/controller/set_mode with a toy mode machine (LANDED -> TAKING_OFF -> HOVER <-> TRACK,
LAND, EMERGENCY/RESET) that refuses what the real controller refuses ("TRACK refused: drone is LANDED").
It also publishes the mocap body array (~bodies_topic) with one static target and one sphere obstacle.
The point is to test the GUI in seconds with known geometry; launch/full_stack.launch is the real thing.

Parameters: ~drones (list of {name, x, y, delay_s}; delay_s makes that drone's set_mode answer late,
to show that the panel does not block), ~target [x, y, z], ~obstacle [x, y, z, radius],
~bodies_topic (default /mocap/bodies), ~rate_hz (default 20).
"""
import math

import rospy
from nav_msgs.msg import Odometry
from pf_tracker.msg import BodyArray, BodyState, ControllerState, Obstacle, ObstacleArray
from pf_tracker.srv import SetMode, SetModeResponse

TAKEOFF_HEIGHT_M = 1.0
CLIMB_RATE_MPS = 1.0
TRACK_SPEED_MPS = 0.8
STANDOFF_M = 1.0
HULL_RADIUS_M = 0.3
NAMES = {ControllerState.LANDED: "LANDED", ControllerState.TAKING_OFF: "TAKING_OFF",
         ControllerState.HOVER: "HOVER", ControllerState.TRACK: "TRACK",
         ControllerState.LANDING: "LANDING", ControllerState.EMERGENCY: "EMERGENCY"}


class FakeDrone:
    def __init__(self, name, x, y, target, obstacle, delay_s=0.0):
        self.name, self.target, self.obstacle, self.delay_s = name, target, obstacle, delay_s
        self.pos = [x, y, 0.0]
        self.yaw = 0.0
        self.mode = ControllerState.LANDED
        self.last_refusal = ""
        self.odom_pub = rospy.Publisher("/%s/odom" % name, Odometry, queue_size=5)
        self.state_pub = rospy.Publisher("/%s/controller/state" % name, ControllerState, queue_size=5)
        self.obst_pub = rospy.Publisher("/%s/obstacles" % name, ObstacleArray, queue_size=5)
        rospy.Service("/%s/controller/set_mode" % name, SetMode, self.set_mode)

    def refuse(self, req, why):
        self.last_refusal = "%s refused: %s" % (req, why)
        return SetModeResponse(False, self.last_refusal)

    def set_mode(self, request):
        if self.delay_s > 0:
            rospy.sleep(self.delay_s)
        req = request.mode.strip().upper()
        mode = NAMES[self.mode]
        if req == "TAKEOFF":
            if self.mode != ControllerState.LANDED:
                return self.refuse(req, "drone is " + mode)
            self.mode = ControllerState.TAKING_OFF
        elif req == "TRACK":
            if self.mode not in (ControllerState.HOVER, ControllerState.TRACK):
                return self.refuse(req, "drone is " + mode)
            self.mode = ControllerState.TRACK
        elif req == "HOVER":
            if self.mode != ControllerState.TRACK and self.mode != ControllerState.HOVER:
                return self.refuse(req, "drone is " + mode)
            self.mode = ControllerState.HOVER
        elif req == "LAND":
            if self.mode == ControllerState.EMERGENCY:
                return self.refuse(req, "drone is EMERGENCY (RESET first)")
            if self.mode != ControllerState.LANDED:
                self.mode = ControllerState.LANDING
        elif req == "EMERGENCY":
            self.mode = ControllerState.EMERGENCY
        elif req == "RESET":
            if self.mode != ControllerState.EMERGENCY:
                return self.refuse(req, "drone is %s (RESET only clears EMERGENCY)" % mode)
            self.mode = ControllerState.LANDED
        else:
            return SetModeResponse(False, "unknown mode '%s'" % request.mode)
        return SetModeResponse(True, "")

    def goal(self):
        tx, ty, tz = self.target
        dx, dy = self.pos[0] - tx, self.pos[1] - ty
        d = math.hypot(dx, dy) or 1.0
        return [tx + STANDOFF_M * dx / d, ty + STANDOFF_M * dy / d, tz]

    def step(self, dt, stamp):
        v = [0.0, 0.0, 0.0]
        goal = self.goal()
        if self.mode == ControllerState.TAKING_OFF:
            v[2] = CLIMB_RATE_MPS
            if self.pos[2] >= TAKEOFF_HEIGHT_M:
                self.mode = ControllerState.HOVER
        elif self.mode == ControllerState.LANDING or self.mode == ControllerState.EMERGENCY:
            v[2] = -CLIMB_RATE_MPS * (3.0 if self.mode == ControllerState.EMERGENCY else 1.0)
            if self.pos[2] <= 0.0 and self.mode == ControllerState.LANDING:
                self.mode = ControllerState.LANDED
        elif self.mode == ControllerState.TRACK:
            e = [g - p for g, p in zip(goal, self.pos)]
            n = math.sqrt(sum(c * c for c in e))
            if n > 1e-3:
                v = [c / n * min(TRACK_SPEED_MPS, n / dt) for c in e]
            self.yaw = math.atan2(self.target[1] - self.pos[1], self.target[0] - self.pos[0])
        self.pos = [p + c * dt for p, c in zip(self.pos, v)]
        self.pos[2] = max(0.0, self.pos[2])

        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, "world", "world"
        odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.position.z = self.pos
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(self.yaw / 2), math.cos(self.yaw / 2)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.linear.z = v
        self.odom_pub.publish(odom)

        ox, oy, oz, r = self.obstacle
        away = [self.pos[0] - ox, self.pos[1] - oy, self.pos[2] - oz]
        dist = math.sqrt(sum(c * c for c in away)) or 1.0
        obstacles = ObstacleArray()
        obstacles.header = odom.header
        obstacles.drone, obstacles.influence_radius_m = self.name, 3.0
        clearance = dist - r - HULL_RADIUS_M
        if clearance < 3.0:
            o = Obstacle()
            o.id, o.clearance_m = "body:ball", clearance
            o.normal.x, o.normal.y, o.normal.z = [c / dist for c in away]
            o.nearest_point.x, o.nearest_point.y, o.nearest_point.z = [ox + r * c / dist for c in (away[0], away[1], away[2])]
            obstacles.obstacles.append(o)
        self.obst_pub.publish(obstacles)

        s = ControllerState()
        s.header = odom.header
        s.drone, s.mode, s.mode_name, s.mapping = self.name, self.mode, NAMES[self.mode], "model"
        s.own_state_ok = s.target_ok = True
        s.last_refusal, s.battery_percent, s.link_state = self.last_refusal, 87.0, "OK"
        s.goal.x, s.goal.y, s.goal.z = goal
        if self.mode == ControllerState.TRACK:
            s.v_attractive.x, s.v_attractive.y, s.v_attractive.z = v
            s.v_command.x, s.v_command.y, s.v_command.z = v
        if clearance < 2.0:
            k = 0.3 / max(clearance, 0.1) ** 2
            s.v_repulsive.x, s.v_repulsive.y = k * away[0] / dist, k * away[1] / dist
        s.nearest_clearance_m = clearance if obstacles.obstacles else float("inf")
        self.state_pub.publish(s)


def main():
    rospy.init_node("fake_fleet")
    target = rospy.get_param("~target", [2.0, 0.0, 1.0])
    obstacle = rospy.get_param("~obstacle", [0.0, 2.0, 1.0, 0.3])
    drones = [FakeDrone(d["name"], d["x"], d["y"], target, obstacle, d.get("delay_s", 0.0))
              for d in rospy.get_param("~drones", [{"name": "drone1", "x": -2.0, "y": 0.0}])]
    bodies_pub = rospy.Publisher(rospy.get_param("~bodies_topic", "/mocap/bodies"), BodyArray, queue_size=2)
    rate_hz = rospy.get_param("~rate_hz", 20.0)
    rate = rospy.Rate(rate_hz)
    while not rospy.is_shutdown():
        stamp = rospy.Time.now()
        for d in drones:
            d.step(1.0 / rate_hz, stamp)
        bodies = BodyArray()
        bodies.header.stamp, bodies.header.frame_id = stamp, "world"
        t = BodyState(name="target1", role=BodyState.ROLE_TARGET)
        t.header = bodies.header
        t.pose.position.x, t.pose.position.y, t.pose.position.z = target
        t.pose.orientation.w = 1.0
        o = BodyState(name="ball", role=BodyState.ROLE_OBSTACLE, shape="sphere", dimensions=[obstacle[3]])
        o.header = bodies.header
        o.pose.position.x, o.pose.position.y, o.pose.position.z = obstacle[:3]
        o.pose.orientation.w = 1.0
        bodies.bodies = [t, o]
        bodies_pub.publish(bodies)
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
