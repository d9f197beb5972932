// ardrone_emulator: one process hosting several emulated AR.Drone 2.0 (core EmulatedDrone), each on
// its own address (127.0.0.N) with the real ports. Publishes each drone's ground truth as
// /sim/<name>/truth (nav_msgs/Odometry: pose and twist both in the world frame) and its protocol
// state as /sim/<name>/status (pf_tracker/ArdroneEmulatorStatus).
//
// Parameters (private):
//   drones: list of {name, ip, x, y, z, yaw [, firmware_profile, existing_session]}   [m, rad];
//           default one drone "drone1" at 127.0.0.2
//   command_latency [s] 0.1, takeoff_altitude [m] 0.8, battery_start [%] 100,
//   battery_flight_minutes 12, world_frame "world", publish_rate [Hz] 100,
//   euler_angle_max [rad] 0.21, control_vz_max [m/s] 0.7, control_yaw [rad/s] 1.75 (initial limits),
//   wind_gust [m/s^2] 0 (off), wind_gust_time_constant [s] 2, wind_seed 1 (drone i uses seed + i)
//   plant: dict of airframe/link parameters for every drone (emulator_plant_params.hpp; the fleet YAML's
//   top-level `plant`), drones[i].plant: the same for one drone, plant_override: applied last (launch
//   argument `plant` of full_stack.launch / sim_world.launch). Defaults: the identified model, perfect link.
//   firmware_profile "2.4.8", existing_session false (+ session_id/profile_id/application_id),
//   ftp_port_alt 21, video_port 5555, client_navdata_port 0 (doc/readme/ardrone.md)
// Environment: PF_LOOPBACK_NET=a.b.c moves every 127.0.0.N address to a.b.c.N (scripts/rostest_isolated.py
// sets it so that concurrent test runs use disjoint addresses; fleet_launch.py moves the drivers too).
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2/LinearMath/Quaternion.h>

#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "pf_tracker/ArdroneEmulatorStatus.h"
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"
#include "emulator_plant_params.hpp"

namespace {

using pf_tracker::ardrone::EmulatedDrone;
using pf_tracker::ardrone::EmulatedDroneConfig;

// 127.0.0.N -> $PF_LOOPBACK_NET.N when that variable is set; other addresses are left alone.
std::string inLoopbackNet(const std::string& ip) {
  const char* net = std::getenv("PF_LOOPBACK_NET");
  const std::string prefix = "127.0.0.";
  if (net == nullptr || *net == '\0' || ip.compare(0, prefix.size(), prefix) != 0) return ip;
  return std::string(net) + "." + ip.substr(prefix.size());
}

double number(XmlRpc::XmlRpcValue& v, const std::string& field) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  throw std::invalid_argument("drones: field '" + field + "' must be a number");
}

std::vector<EmulatedDroneConfig> readDrones(ros::NodeHandle& pnh, const EmulatedDroneConfig& base) {
  XmlRpc::XmlRpcValue list;
  if (!pnh.getParam("drones", list)) {
    EmulatedDroneConfig only = base;
    only.ip = inLoopbackNet(only.ip);
    XmlRpc::XmlRpcValue override_plant;
    if (pnh.getParam("plant_override", override_plant)) pf_tracker::applyPlant(override_plant, only, "plant_override");
    return {only};
  }
  if (list.getType() != XmlRpc::XmlRpcValue::TypeArray || list.size() == 0) {
    throw std::invalid_argument("drones must be a non-empty list of {name, ip, x, y, z, yaw}");
  }
  std::vector<EmulatedDroneConfig> out;
  for (int i = 0; i < list.size(); ++i) {
    XmlRpc::XmlRpcValue& d = list[i];
    if (d.getType() != XmlRpc::XmlRpcValue::TypeStruct || !d.hasMember("name") || !d.hasMember("ip")) {
      throw std::invalid_argument("drones[" + std::to_string(i) + "] needs at least name and ip");
    }
    EmulatedDroneConfig c = base;
    c.name = static_cast<std::string>(d["name"]);
    c.ip = inLoopbackNet(static_cast<std::string>(d["ip"]));
    for (const char* k : {"x", "y", "z"}) {
      if (d.hasMember(k)) c.start_position_W[k[0] - 'x'] = number(d[k], k);
    }
    if (d.hasMember("yaw")) c.start_yaw_rad = number(d["yaw"], "yaw");
    if (d.hasMember("firmware_profile")) c.firmware_profile = static_cast<std::string>(d["firmware_profile"]);
    if (d.hasMember("existing_session") && static_cast<bool>(d["existing_session"])) {
      c.existing_session = {"d2e081a3", "be27e2e4", "b0a9ddb3"};  // as FreeFlight would leave one open
    }
    c.link.seed += static_cast<std::uint32_t>(i);  // one link stream per drone
    if (d.hasMember("plant")) pf_tracker::applyPlant(d["plant"], c, "drones[" + std::to_string(i) + "].plant");
    XmlRpc::XmlRpcValue override_plant;
    if (pnh.getParam("plant_override", override_plant)) pf_tracker::applyPlant(override_plant, c, "plant_override");
    c.validate();
    out.push_back(c);
  }
  return out;
}

struct Hosted {
  std::unique_ptr<EmulatedDrone> drone;
  ros::Publisher truth, status;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "ardrone_emulator");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  EmulatedDroneConfig base;
  pnh.param("command_latency", base.command_latency_s, base.command_latency_s);
  pnh.param("takeoff_altitude", base.takeoff_altitude_m, base.takeoff_altitude_m);
  pnh.param("battery_start", base.battery_start_percent, base.battery_start_percent);
  pnh.param("battery_flight_minutes", base.battery_flight_minutes, base.battery_flight_minutes);
  pnh.param("euler_angle_max", base.limits.euler_angle_max_rad, base.limits.euler_angle_max_rad);
  pnh.param("control_vz_max", base.limits.control_vz_max_mps, base.limits.control_vz_max_mps);
  pnh.param("control_yaw", base.limits.control_yaw_radps, base.limits.control_yaw_radps);
  pnh.param("wind_gust", base.wind_gust_mps2, base.wind_gust_mps2);
  pnh.param("wind_gust_time_constant", base.wind_gust_time_constant_s, base.wind_gust_time_constant_s);
  int wind_seed = 1;
  pnh.param("wind_seed", wind_seed, wind_seed);
  // Protocol behaviour (issue 16): firmware profile, a multiconfig session left open by another app,
  // the FTP copy on port 21, the video port, and the mode for clients that bind 5554 themselves.
  pnh.param("firmware_profile", base.firmware_profile, base.firmware_profile);
  if (pnh.param("existing_session", false)) {
    base.existing_session.session = pnh.param<std::string>("session_id", "d2e081a3");
    base.existing_session.profile = pnh.param<std::string>("profile_id", "be27e2e4");
    base.existing_session.application = pnh.param<std::string>("application_id", "b0a9ddb3");
  }
  base.ftp_port_alt = static_cast<std::uint16_t>(pnh.param("ftp_port_alt", static_cast<int>(base.ftp_port_alt)));
  base.video_port = static_cast<std::uint16_t>(pnh.param("video_port", static_cast<int>(base.video_port)));
  base.client_navdata_port =
      static_cast<std::uint16_t>(pnh.param("client_navdata_port", static_cast<int>(base.client_navdata_port)));
  const std::string world_frame = pnh.param<std::string>("world_frame", "world");
  const double publish_rate_hz = pnh.param("publish_rate", 100.0);

  std::vector<Hosted> hosted;
  try {
    if (!(publish_rate_hz > 0.0 && publish_rate_hz <= 1000.0)) {
      throw std::invalid_argument("publish_rate must be in (0, 1000] Hz, got " + std::to_string(publish_rate_hz));
    }
    XmlRpc::XmlRpcValue plant;
    if (pnh.getParam("plant", plant)) pf_tracker::applyPlant(plant, base, "plant");
    auto drones = readDrones(pnh, base);
    for (std::size_t i = 0; i < drones.size(); ++i) {
      drones[i].wind_seed = static_cast<unsigned>(wind_seed) + static_cast<unsigned>(i);  // one stream per drone
    }
    for (const auto& cfg : drones) {
      Hosted h;
      h.drone = std::make_unique<EmulatedDrone>(cfg);
      ros::NodeHandle sim(nh, "sim");
      ros::NodeHandle drone_nh(sim, cfg.name);
      h.truth = drone_nh.advertise<nav_msgs::Odometry>("truth", 10);
      h.status = drone_nh.advertise<pf_tracker::ArdroneEmulatorStatus>("status", 10);
      h.drone->start();
      for (const auto& w : h.drone->warnings()) ROS_WARN("ardrone_emulator: '%s': %s", cfg.name.c_str(), w.c_str());
      ROS_INFO("ardrone_emulator: '%s' on %s (5554/5556 UDP, 5559 TCP) at (%.2f, %.2f, %.2f) yaw %.2f rad",
               cfg.name.c_str(), cfg.ip.c_str(), cfg.start_position_W.x(), cfg.start_position_W.y(),
               cfg.start_position_W.z(), cfg.start_yaw_rad);
      hosted.push_back(std::move(h));
    }
  } catch (const std::exception& e) {
    ROS_FATAL("ardrone_emulator: %s", e.what());
    return 1;
  }

  ros::Rate rate(publish_rate_hz);
  while (ros::ok()) {
    const ros::Time now = ros::Time::now();
    for (auto& h : hosted) {
      const auto s = h.drone->snapshot();
      nav_msgs::Odometry odom;
      odom.header.stamp = now;
      odom.header.frame_id = world_frame;
      odom.child_frame_id = h.drone->config().name;
      odom.pose.pose.position.x = s.dynamics.position_W.x();
      odom.pose.pose.position.y = s.dynamics.position_W.y();
      odom.pose.pose.position.z = s.dynamics.position_W.z();
      tf2::Quaternion q;
      q.setRPY(s.dynamics.roll_rad, s.dynamics.pitch_rad, s.dynamics.yaw_rad);
      odom.pose.pose.orientation.x = q.x();
      odom.pose.pose.orientation.y = q.y();
      odom.pose.pose.orientation.z = q.z();
      odom.pose.pose.orientation.w = q.w();
      odom.twist.twist.linear.x = s.dynamics.velocity_W.x();
      odom.twist.twist.linear.y = s.dynamics.velocity_W.y();
      odom.twist.twist.linear.z = s.dynamics.velocity_W.z();
      odom.twist.twist.angular.z = s.dynamics.yaw_rate_radps;
      h.truth.publish(odom);

      pf_tracker::ArdroneEmulatorStatus st;
      st.header.stamp = now;
      st.name = h.drone->config().name;
      st.drone_state = s.drone_state;
      st.control_state = static_cast<std::uint16_t>(s.control_state);
      st.battery_percent = static_cast<float>(s.battery_percent);
      st.subscribed = s.subscribed;
      st.pcmd_progressive = s.pcmd_progressive;
      st.pcmd_roll = s.pcmd_roll;
      st.pcmd_pitch = s.pcmd_pitch;
      st.pcmd_gaz = s.pcmd_gaz;
      st.pcmd_yaw = s.pcmd_yaw;
      st.pcmd_age = s.pcmd_age_s;
      st.hover_since = s.hover_since_s;
      st.watchdog_hold = s.watchdog_hold;
      st.last_ref = s.last_ref;
      st.at_accepted = s.at_accepted;
      st.at_rejected = s.at_rejected;
      st.navdata_sent = s.navdata_sent;
      st.firmware_profile = h.drone->config().firmware_profile;
      st.configs_ignored = s.configs_ignored;
      st.euler_angle_max = static_cast<float>(s.limits.euler_angle_max_rad);
      st.control_vz_max = static_cast<float>(s.limits.control_vz_max_mps);
      st.control_yaw = static_cast<float>(s.limits.control_yaw_radps);
      st.altitude_max = static_cast<float>(s.altitude_max_m);
      h.status.publish(st);
    }
    ros::spinOnce();
    rate.sleep();
  }
  for (auto& h : hosted) h.drone->stop();
  return 0;
}
