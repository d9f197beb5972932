// ardrone_profiles.test: every emulator firmware profile flown by the driver nodelet at once (full /
// demo navdata, with / without an open multiconfig session, indoor / outdoor, realtime / looprate
// publishing), through ardrone_autonomy's interface. Flight judged by /sim/<name>/truth.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/Vector3Stamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <netinet/in.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <sys/socket.h>
#include <tf2_ros/transform_listener.h>
#include <unistd.h>
#include <arpa/inet.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pf_tracker/ArdroneEmulatorStatus.h"
#include "pf_tracker/FlightAnim.h"
#include "pf_tracker/LedAnim.h"
#include "pf_tracker/Navdata.h"
#include "pf_tracker/NavdataExtra.h"

namespace {

constexpr unsigned kHovering = 4, kLanded = 2;
constexpr std::uint32_t kDemoBit = 1u << 10;

bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < end && ros::ok()) {
    if (done()) return true;
    ros::WallDuration(0.01).sleep();
  }
  return done();
}

struct Drone {
  std::string name, ip;
  bool demo = false, realtime = true;
  double yaw = 0;
  ros::Subscriber nav_sub, extra_sub, mag_sub, odom_sub, truth_sub, status_sub;
  pf_tracker::ArdroneEmulatorStatus status;
  bool have_status = false;
  ros::Publisher takeoff, land, cmd;
  std::mutex m;
  pf_tracker::Navdata nav;
  pf_tracker::NavdataExtra extra;
  geometry_msgs::Vector3Stamped mag;
  nav_msgs::Odometry odom, truth;
  int nav_count = 0, mag_count = 0, odom_count = 0;
  bool have_truth = false;
  template <class T>
  T get(T Drone::*field) {
    std::lock_guard<std::mutex> l(m);
    return this->*field;
  }
};

std::vector<std::unique_ptr<Drone>> g_drones;
std::mutex g_diag_mutex;
std::map<std::string, diagnostic_msgs::DiagnosticStatus> g_diag;  // by hardware id
std::unique_ptr<tf2_ros::Buffer> g_tf;

std::string diagValue(const diagnostic_msgs::DiagnosticStatus& s, const std::string& key) {
  for (const auto& kv : s.values) {
    if (kv.key == key) return kv.value;
  }
  return "<absent>";
}

// The emulator's configuration dump over TCP 5559 (it also takes AT*CTRL on that socket).
std::string configDump(const std::string& ip) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(5559);
  ::inet_pton(AF_INET, ip.c_str(), &a.sin_addr);
  std::string dump;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    const std::string ask = "AT*CTRL=0,4,0\r";
    ::send(fd, ask.data(), ask.size(), MSG_NOSIGNAL);
    char buf[1024];
    while (dump.find('\0') == std::string::npos) {
      const ssize_t r = ::recv(fd, buf, sizeof buf, 0);
      if (r <= 0) break;
      dump.append(buf, static_cast<std::size_t>(r));
    }
  }
  ::close(fd);
  return dump;
}

void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& a) {
  std::lock_guard<std::mutex> l(g_diag_mutex);
  for (const auto& s : a->status) g_diag[s.hardware_id] = s;
}

}  // namespace

TEST(Profiles, EveryDroneConnectsWithItsConfigurationReadBack) {
  for (auto& d : g_drones) {
    ASSERT_TRUE(waitFor([&] { return d->get(&Drone::nav_count) > 5 && d->get(&Drone::have_truth); }, 20.0))
        << d->name << ": no navdata on ardrone/navdata";
    EXPECT_EQ((d->get(&Drone::extra).drone_state & kDemoBit) != 0, d->demo) << d->name << ": navdata_demo (0/1 param)";
    EXPECT_EQ(d->get(&Drone::nav).header.frame_id, d->name + "/ardrone_base_link") << d->name;
  }
  for (auto& d : g_drones) {
    const std::string hw = "ardrone@" + d->ip;
    ASSERT_TRUE(waitFor([&] {
      std::lock_guard<std::mutex> l(g_diag_mutex);
      const auto it = g_diag.find(hw);
      return it != g_diag.end() && diagValue(it->second, "link") == "connected" &&
             diagValue(it->second, "config verified") == "true";
    }, 15.0)) << d->name << ": link not connected with a verified configuration";
    {
      std::lock_guard<std::mutex> l(g_diag_mutex);
      const auto& s = g_diag[hw];
      EXPECT_EQ(diagValue(s, "config mismatches"), "") << d->name;
      EXPECT_EQ(diagValue(s, "navdata rejected"), "0") << d->name << ": " << diagValue(s, "last navdata error");
    }
    // What the drone itself holds (emulator status, not the driver's belief): the launch file's
    // limits (euler 0.25 rad, vz 700 mm/s, yaw 1.75 rad/s, altitude 3 m), none of them ignored.
    ASSERT_TRUE(d->get(&Drone::have_status)) << d->name;
    const auto st = d->get(&Drone::status);
    EXPECT_EQ(st.configs_ignored, 0u) << d->name << " (" << st.firmware_profile << ")";
    EXPECT_NEAR(st.euler_angle_max, 0.25, 1e-6) << d->name << " (" << st.firmware_profile << ")";
    EXPECT_NEAR(st.control_vz_max, 0.7, 1e-6) << d->name;
    EXPECT_NEAR(st.control_yaw, 1.75, 1e-6) << d->name;
    EXPECT_NEAR(st.altitude_max, 3.0, 1e-6) << d->name;
    // OK once the 1 s rate window after the handshake is full.
    std::string message;
    EXPECT_TRUE(waitFor([&] {
      std::lock_guard<std::mutex> l(g_diag_mutex);
      message = g_diag[hw].message;
      return g_diag[hw].level == 0;
    }, 4.0)) << d->name << ": " << message;
  }
}

TEST(Profiles, PublishRateFollowsRealtimeOrLooprate) {
  std::vector<int> before;
  for (auto& d : g_drones) before.push_back(d->get(&Drone::nav_count));
  ros::WallDuration(2.0).sleep();
  for (std::size_t i = 0; i < g_drones.size(); ++i) {
    auto& d = *g_drones[i];
    const double rate = (d.get(&Drone::nav_count) - before[i]) / 2.0;
    RecordProperty(d.name + "_navdata_hz", std::to_string(rate));
    if (d.demo) {
      EXPECT_GT(rate, 8.0) << d.name << " demo navdata";
      EXPECT_LT(rate, 17.0) << d.name << " demo navdata";
    } else if (d.realtime) {
      EXPECT_GT(rate, 100.0) << d.name << ": realtime full navdata (200 Hz from the drone)";
    } else {
      EXPECT_LE(rate, 31.0) << d.name << ": realtime_navdata 0 publishes at looprate (30 Hz)";
      EXPECT_GT(rate, 15.0) << d.name;
    }
  }
}

TEST(Profiles, MagOdometryAndTfAsArdroneAutonomy) {
  for (auto& d : g_drones) {
    if (d->demo) continue;  // the magnetometer is a full-navdata option
    ASSERT_TRUE(waitFor([&] { return d->get(&Drone::mag_count) > 0; }, 3.0)) << d->name << ": no ardrone/mag";
    const auto v = d->get(&Drone::mag).vector;
    EXPECT_NEAR(std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z), 1.0, 1e-6) << d->name;
  }
  for (auto& d : g_drones) {
    ASSERT_TRUE(waitFor([&] { return d->get(&Drone::odom_count) > 0; }, 3.0)) << d->name << ": no ardrone/odometry";
    const auto o = d->get(&Drone::odom);
    EXPECT_EQ(o.header.frame_id, d->name + "/odom");
    EXPECT_EQ(o.child_frame_id, d->name + "/ardrone_base_link");
    std::string err;
    EXPECT_TRUE(waitFor([&] {
      return g_tf->canTransform(d->name + "/odom", d->name + "/ardrone_base_link", ros::Time(0), &err) &&
             g_tf->canTransform(d->name + "/ardrone_base_link", d->name + "/ardrone_base_frontcam", ros::Time(0), &err) &&
             g_tf->canTransform(d->name + "/ardrone_base_link", d->name + "/ardrone_base_bottomcam", ros::Time(0), &err);
    }, 3.0)) << d->name << ": " << err;
  }
}

TEST(Profiles, AllFlyForwardAlongTheirHeadingAndLand) {
  for (auto& d : g_drones) d->takeoff.publish(std_msgs::Empty());
  for (auto& d : g_drones) {
    ASSERT_TRUE(waitFor([&] { return d->get(&Drone::nav).state == kHovering; }, 10.0)) << d->name << ": no HOVERING";
  }
  std::vector<nav_msgs::Odometry> t0, o0;
  for (auto& d : g_drones) {
    t0.push_back(d->get(&Drone::truth));
    o0.push_back(d->get(&Drone::odom));
  }
  geometry_msgs::Twist fwd;
  fwd.linear.x = 0.4;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(1.5);
  while (ros::WallTime::now() < end) {
    for (auto& d : g_drones) d->cmd.publish(fwd);
    ros::WallDuration(0.05).sleep();
  }
  for (auto& d : g_drones) d->cmd.publish(geometry_msgs::Twist());
  ros::WallDuration(0.3).sleep();
  for (std::size_t i = 0; i < g_drones.size(); ++i) {
    auto& d = *g_drones[i];
    const auto t1 = d.get(&Drone::truth), o1 = d.get(&Drone::odom);
    const double dx = t1.pose.pose.position.x - t0[i].pose.pose.position.x;
    const double dy = t1.pose.pose.position.y - t0[i].pose.pose.position.y;
    const double forward = dx * std::cos(d.yaw) + dy * std::sin(d.yaw);
    EXPECT_GT(forward, 0.2) << d.name << ": forward " << forward << " m along heading " << d.yaw;
    EXPECT_LT(std::abs(-dx * std::sin(d.yaw) + dy * std::cos(d.yaw)), 0.5 * forward) << d.name << " sideways";
    // ardrone/odometry turns the same way as the truth (the heading offset is the start yaw).
    const double ox = o1.pose.pose.position.x - o0[i].pose.pose.position.x;
    const double oy = o1.pose.pose.position.y - o0[i].pose.pose.position.y;
    const double odom_dir = std::atan2(oy, ox), truth_dir = std::atan2(dy, dx);
    EXPECT_LT(std::abs(std::remainder(odom_dir - truth_dir, 2 * M_PI)), 0.3)
        << d.name << ": odometry direction " << odom_dir << " vs truth " << truth_dir;
    RecordProperty(d.name + "_forward_m", std::to_string(forward));
  }
  for (auto& d : g_drones) d->land.publish(std_msgs::Empty());
  for (auto& d : g_drones) {
    EXPECT_TRUE(waitFor([&] { return d->get(&Drone::nav).state == kLanded; }, 8.0)) << d->name << ": not landed";
  }
}

TEST(Profiles, AnimationServicesReachTheDrone) {
  auto& d = *g_drones.front();
  ros::NodeHandle nh(d.name);
  pf_tracker::FlightAnim anim;
  anim.request.type = 16;  // FLIP_AHEAD
  anim.request.duration = 0;
  ASSERT_TRUE(ros::service::waitForService(d.name + "/ardrone/setflightanimation", 5000));
  ASSERT_TRUE(ros::service::call(d.name + "/ardrone/setflightanimation", anim));
  EXPECT_TRUE(anim.response.result);
  pf_tracker::LedAnim led;
  led.request.type = 13;  // ardrone_autonomy's BLINK_STANDARD = firmware 20
  led.request.freq = 2.0f;
  led.request.duration = 3;
  ASSERT_TRUE(ros::service::call(d.name + "/ardrone/setledanimation", led));
  EXPECT_TRUE(led.response.result);
  std::string dump;
  EXPECT_TRUE(waitFor([&] {
    dump = configDump(d.ip);
    return dump.find("control:flight_anim = 16,15\n") != std::string::npos &&
           dump.find("leds:leds_anim = 20,") != std::string::npos;
  }, 3.0)) << "the SDK default 15 ms for FLIP_AHEAD via CONFIG, LED id 20; dump:\n" << dump;
  led.request.type = 14;
  ASSERT_TRUE(ros::service::call(d.name + "/ardrone/setledanimation", led));
  EXPECT_FALSE(led.response.result) << "type 14 is outside ardrone_autonomy's 0..13";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "ardrone_profiles_test");
  ros::NodeHandle nh, pnh("~");
  XmlRpc::XmlRpcValue list;
  if (!pnh.getParam("drones", list) || list.getType() != XmlRpc::XmlRpcValue::TypeArray) {
    ROS_FATAL("ardrone_profiles_test: ~drones missing");
    return 1;
  }
  const std::string net = pnh.param<std::string>("loopback_net", "127.0.0");
  for (int i = 0; i < list.size(); ++i) {
    auto d = std::make_unique<Drone>();
    d->name = static_cast<std::string>(list[i]["name"]);
    d->ip = net + "." + std::to_string(static_cast<int>(list[i]["host"]));
    d->demo = static_cast<int>(list[i]["demo"]) != 0;
    d->realtime = static_cast<int>(list[i]["realtime"]) != 0;
    d->yaw = static_cast<double>(list[i]["yaw"]);
    Drone* p = d.get();
    ros::NodeHandle dn(d->name);
    d->nav_sub = dn.subscribe<pf_tracker::Navdata>("ardrone/navdata", 100, [p](const pf_tracker::Navdata::ConstPtr& m) {
      std::lock_guard<std::mutex> l(p->m);
      p->nav = *m;
      ++p->nav_count;
    });
    d->extra_sub = dn.subscribe<pf_tracker::NavdataExtra>("ardrone/navdata_extra", 10,
                                                          [p](const pf_tracker::NavdataExtra::ConstPtr& m) {
                                                            std::lock_guard<std::mutex> l(p->m);
                                                            p->extra = *m;
                                                          });
    d->mag_sub = dn.subscribe<geometry_msgs::Vector3Stamped>("ardrone/mag", 10,
                                                             [p](const geometry_msgs::Vector3Stamped::ConstPtr& m) {
                                                               std::lock_guard<std::mutex> l(p->m);
                                                               p->mag = *m;
                                                               ++p->mag_count;
                                                             });
    d->odom_sub = dn.subscribe<nav_msgs::Odometry>("ardrone/odometry", 10, [p](const nav_msgs::Odometry::ConstPtr& m) {
      std::lock_guard<std::mutex> l(p->m);
      p->odom = *m;
      ++p->odom_count;
    });
    d->truth_sub = nh.subscribe<nav_msgs::Odometry>("sim/" + d->name + "/truth", 10,
                                                    [p](const nav_msgs::Odometry::ConstPtr& m) {
                                                      std::lock_guard<std::mutex> l(p->m);
                                                      p->truth = *m;
                                                      p->have_truth = true;
                                                    });
    d->status_sub = nh.subscribe<pf_tracker::ArdroneEmulatorStatus>(
        "sim/" + d->name + "/status", 10, [p](const pf_tracker::ArdroneEmulatorStatus::ConstPtr& m) {
          std::lock_guard<std::mutex> l(p->m);
          p->status = *m;
          p->have_status = true;
        });
    d->takeoff = dn.advertise<std_msgs::Empty>("ardrone/takeoff", 1, true);
    d->land = dn.advertise<std_msgs::Empty>("ardrone/land", 1, true);
    d->cmd = dn.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    g_drones.push_back(std::move(d));
  }
  ros::Subscriber diag = nh.subscribe("/diagnostics", 50, &onDiagnostics);
  g_tf = std::make_unique<tf2_ros::Buffer>();
  tf2_ros::TransformListener listener(*g_tf);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int r = RUN_ALL_TESTS();
  spinner.stop();
  return r;
}
