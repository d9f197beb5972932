// Driver + emulator over real UDP on loopback (issue 3 item 5). The .test files start
// ardrone_emulator and one ArdroneDriverNodelet per drone; this node flies them through the
// ardrone_autonomy topics and checks the emulator's ground truth (/sim/<name>/truth) and protocol
// state (/sim/<name>/status). Each suite is a scenario whose cases run in order.
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/NodeletUnload.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>

#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "pf_tracker/ArdroneEmulatorStatus.h"
#include "pf_tracker/Navdata.h"
#include "pf_tracker/NavdataExtra.h"

namespace {

constexpr std::uint16_t kLanded = 2, kHovering = 4, kFlying = 3;
constexpr std::uint32_t kEmergencyBit = 1u << 31;

// Everything the test sees of one drone.
class Probe {
 public:
  explicit Probe(const std::string& name) : nh_(name), sim_(ros::NodeHandle("sim"), name) {
    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    takeoff_pub_ = nh_.advertise<std_msgs::Empty>("ardrone/takeoff", 1, true);
    land_pub_ = nh_.advertise<std_msgs::Empty>("ardrone/land", 1, true);
    reset_pub_ = nh_.advertise<std_msgs::Empty>("ardrone/reset", 1);
    nav_sub_ = nh_.subscribe("ardrone/navdata", 10, &Probe::onNav, this);
    extra_sub_ = nh_.subscribe("ardrone/navdata_extra", 10, &Probe::onExtra, this);
    truth_sub_ = sim_.subscribe("truth", 10, &Probe::onTruth, this);
    status_sub_ = sim_.subscribe("status", 10, &Probe::onStatus, this);
  }
  pf_tracker::Navdata nav() { std::lock_guard<std::mutex> l(m_); return nav_; }
  pf_tracker::NavdataExtra extra() { std::lock_guard<std::mutex> l(m_); return extra_; }
  nav_msgs::Odometry truth() { std::lock_guard<std::mutex> l(m_); return truth_; }
  pf_tracker::ArdroneEmulatorStatus status() { std::lock_guard<std::mutex> l(m_); return status_; }
  bool ready() { std::lock_guard<std::mutex> l(m_); return have_nav_ && have_truth_ && have_status_; }
  double yaw() {
    const auto q = truth().pose.pose.orientation;
    return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  }
  double x() { return truth().pose.pose.position.x; }
  double y() { return truth().pose.pose.position.y; }
  double z() { return truth().pose.pose.position.z; }
  double horizontalSpeed() {
    const auto v = truth().twist.twist.linear;
    return std::hypot(v.x, v.y);
  }
  void takeoff() { takeoff_pub_.publish(std_msgs::Empty()); }
  void land() { land_pub_.publish(std_msgs::Empty()); }
  void reset() { reset_pub_.publish(std_msgs::Empty()); }
  void command(double lx, double ly, double lz, double az) {
    geometry_msgs::Twist t;
    t.linear.x = lx;
    t.linear.y = ly;
    t.linear.z = lz;
    t.angular.z = az;
    cmd_pub_.publish(t);
    last_cmd_ = ros::Time::now();
  }
  ros::Time lastCommand() const { return last_cmd_; }
  bool connected() { return cmd_pub_.getNumSubscribers() > 0 && ready(); }

 private:
  void onNav(const pf_tracker::Navdata::ConstPtr& m) { std::lock_guard<std::mutex> l(m_); nav_ = *m; have_nav_ = true; }
  void onExtra(const pf_tracker::NavdataExtra::ConstPtr& m) { std::lock_guard<std::mutex> l(m_); extra_ = *m; }
  void onTruth(const nav_msgs::Odometry::ConstPtr& m) { std::lock_guard<std::mutex> l(m_); truth_ = *m; have_truth_ = true; }
  void onStatus(const pf_tracker::ArdroneEmulatorStatus::ConstPtr& m) {
    std::lock_guard<std::mutex> l(m_);
    status_ = *m;
    have_status_ = true;
  }
  ros::NodeHandle nh_, sim_;
  ros::Publisher cmd_pub_, takeoff_pub_, land_pub_, reset_pub_;
  ros::Subscriber nav_sub_, extra_sub_, truth_sub_, status_sub_;
  std::mutex m_;
  pf_tracker::Navdata nav_;
  pf_tracker::NavdataExtra extra_;
  nav_msgs::Odometry truth_;
  pf_tracker::ArdroneEmulatorStatus status_;
  bool have_nav_ = false, have_truth_ = false, have_status_ = false;
  ros::Time last_cmd_;
};

// Polls `done` every 10 ms for at most timeout_s; returns whether it became true.
bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < end) {
    if (done()) return true;
    ros::WallDuration(0.01).sleep();
  }
  return done();
}

// Publishes the command at 30 Hz for duration_s (for several drones at once: all of `probes`).
void fly(const std::vector<Probe*>& probes, const std::vector<geometry_msgs::Twist>& cmds, double duration_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(duration_s);
  while (ros::ok() && ros::WallTime::now() < end) {
    for (std::size_t i = 0; i < probes.size(); ++i) {
      probes[i]->command(cmds[i].linear.x, cmds[i].linear.y, cmds[i].linear.z, cmds[i].angular.z);
    }
    ros::WallDuration(1.0 / 30.0).sleep();
  }
}
geometry_msgs::Twist twist(double lx, double ly, double lz = 0.0, double az = 0.0) {
  geometry_msgs::Twist t;
  t.linear.x = lx;
  t.linear.y = ly;
  t.linear.z = lz;
  t.angular.z = az;
  return t;
}

std::unique_ptr<Probe> probe_a, probe_b;

void takeoffAndHover(Probe& p) {
  ASSERT_TRUE(waitFor([&] { return p.connected(); }, 15.0)) << "driver/emulator topics never came up";
  ASSERT_TRUE(waitFor([&] { return p.nav().state == kLanded; }, 10.0)) << "drone not LANDED at start";
  const ros::WallTime t0 = ros::WallTime::now();
  p.takeoff();
  const bool hovering = waitFor([&] { return p.nav().state == kHovering && p.status().control_state == kHovering; }, 5.0);
  const double elapsed = (ros::WallTime::now() - t0).toSec();
  ASSERT_TRUE(hovering) << "not HOVERING 5 s after takeoff; navdata state " << p.nav().state;
  EXPECT_NEAR(p.z() - 0.0, 0.8, 0.1) << "hover height";
  EXPECT_NEAR(p.nav().altd, 800, 100) << "navdata altd [mm]";
  testing::Test::RecordProperty("takeoff_to_hover_s", std::to_string(elapsed));
}

// Moves with cmd (fractions) for 1.5 s, then lets the drone's own hover brake it.
void expectDisplacement(Probe& p, double lx, double ly, double ex, double ey, const char* what) {
  const double x0 = p.x(), y0 = p.y(), z0 = p.z();
  fly({&p}, {twist(lx, ly)}, 1.5);
  const double dx = p.x() - x0, dy = p.y() - y0;
  const double along = dx * ex + dy * ey, across = -dx * ey + dy * ex;
  EXPECT_GT(along, 0.3) << what << ": moved (" << dx << ", " << dy << ")";
  EXPECT_LT(std::abs(across), 0.3 * along) << what << ": moved (" << dx << ", " << dy << ")";
  EXPECT_NEAR(p.z(), z0, 0.1) << what << ": altitude changed";
  fly({&p}, {twist(0, 0)}, 2.0);  // brake before the next case
}

}  // namespace

// ---------------------------------------------------------------- single drone, heading 0
TEST(Flight, TakeoffReachesHoveringNear08mWithin5s) {
  probe_a = std::make_unique<Probe>("a");
  takeoffAndHover(*probe_a);
}

TEST(Flight, LinearXAtHeading0MovesTowardWorldPlusX) {
  ASSERT_NEAR(probe_a->yaw(), 0.0, 0.05);
  expectDisplacement(*probe_a, 0.5, 0.0, 1.0, 0.0, "linear.x at heading 0");
}

TEST(Flight, LinearYAtHeading0MovesTowardWorldPlusY) {
  expectDisplacement(*probe_a, 0.0, 0.5, 0.0, 1.0, "linear.y at heading 0");
}

TEST(Flight, AllZeroCmdVelBringsVelocityToZero) {
  fly({probe_a.get()}, {twist(0.8, 0.0)}, 1.0);
  ASSERT_GT(probe_a->horizontalSpeed(), 0.5);
  fly({probe_a.get()}, {twist(0, 0)}, 3.0);
  EXPECT_LT(probe_a->horizontalSpeed(), 0.15);
  EXPECT_FALSE(probe_a->status().pcmd_progressive) << "all-zero cmd_vel must be sent as hover (flag 0)";
  EXPECT_EQ(probe_a->nav().state, kHovering);
}

TEST(Flight, StoppingCmdVelMakesTheDriverHoverWithinHalfASecond) {
  fly({probe_a.get()}, {twist(0.3, 0.0)}, 1.0);
  ASSERT_TRUE(probe_a->status().pcmd_progressive);
  const ros::Time last = probe_a->lastCommand();
  ASSERT_TRUE(waitFor([&] { return !probe_a->status().pcmd_progressive; }, 2.0)) << "driver never hovered";
  const auto st = probe_a->status();
  // When the emulator saw the first hover PCMD (its arrival, before the emulated latency).
  const double switched_after_s = (st.header.stamp - ros::Duration(st.hover_since) - last).toSec();
  EXPECT_LT(switched_after_s, 0.5);
  EXPECT_GT(switched_after_s, 0.2) << "hover came before cmd_vel_timeout (0.3 s)";
  RecordProperty("stale_to_hover_s", std::to_string(switched_after_s));
  fly({probe_a.get()}, {twist(0, 0)}, 1.5);
}

TEST(Flight, YawLeftTurnsCounterClockwise) {
  const double yaw0 = probe_a->yaw();
  fly({probe_a.get()}, {twist(0, 0, 0, 0.5)}, 0.8);
  fly({probe_a.get()}, {twist(0, 0)}, 0.5);
  EXPECT_GT(probe_a->yaw() - yaw0, 0.3) << "angular.z > 0 must turn left (CCW)";
}

TEST(Flight, LandEndsLanded) {
  probe_a->land();
  ASSERT_TRUE(waitFor([&] { return probe_a->nav().state == kLanded; }, 6.0)) << "state " << probe_a->nav().state;
  EXPECT_LT(probe_a->z(), 0.05);
}

TEST(Flight, ResetTogglesEmergency) {
  ASSERT_EQ(probe_a->extra().drone_state & kEmergencyBit, 0u);
  probe_a->reset();
  ASSERT_TRUE(waitFor([&] { return (probe_a->extra().drone_state & kEmergencyBit) != 0; }, 3.0)) << "no emergency";
  ros::WallDuration(1.2).sleep();  // the driver drops SELECT once it sees the bit change
  EXPECT_NE(probe_a->extra().drone_state & kEmergencyBit, 0u) << "emergency must persist until the next reset";
  probe_a->reset();
  ASSERT_TRUE(waitFor([&] { return (probe_a->extra().drone_state & kEmergencyBit) == 0; }, 3.0)) << "still emergency";
  EXPECT_EQ(probe_a->nav().state, kLanded);
  EXPECT_EQ(probe_a->status().at_rejected, 0u) << "the driver sent AT commands the drone rejected";
}

// ---------------------------------------------------------------- two drones, headings 0 and 90 deg
TEST(Fleet, BothTakeOffTogether) {
  probe_a = std::make_unique<Probe>("a");
  probe_b = std::make_unique<Probe>("b");
  ASSERT_TRUE(waitFor([&] { return probe_a->connected() && probe_b->connected(); }, 15.0));
  ASSERT_NEAR(probe_b->yaw(), M_PI / 2, 0.05) << "start pose from the drones parameter";
  ASSERT_TRUE(waitFor([&] { return probe_a->nav().state == kLanded && probe_b->nav().state == kLanded; }, 10.0));
  probe_a->takeoff();
  probe_b->takeoff();
  ASSERT_TRUE(waitFor([&] { return probe_a->nav().state == kHovering && probe_b->nav().state == kHovering; }, 5.0));
  EXPECT_NEAR(probe_a->z(), 0.8, 0.1);
  EXPECT_NEAR(probe_b->z(), 0.8, 0.1);
}

TEST(Fleet, LinearXFollowsEachHeading) {
  const double ax = probe_a->x(), ay = probe_a->y(), bx = probe_b->x(), by = probe_b->y();
  fly({probe_a.get(), probe_b.get()}, {twist(0.5, 0), twist(0.5, 0)}, 1.5);
  EXPECT_GT(probe_a->x() - ax, 0.3) << "a (heading 0) must move +x";
  EXPECT_LT(std::abs(probe_a->y() - ay), 0.1);
  EXPECT_GT(probe_b->y() - by, 0.3) << "b (heading 90) must move +y";
  EXPECT_LT(std::abs(probe_b->x() - bx), 0.1);
  fly({probe_a.get(), probe_b.get()}, {twist(0, 0), twist(0, 0)}, 2.0);
}

TEST(Fleet, LinearYFollowsEachHeading) {
  const double ax = probe_a->x(), ay = probe_a->y(), bx = probe_b->x(), by = probe_b->y();
  fly({probe_a.get(), probe_b.get()}, {twist(0, 0.5), twist(0, 0.5)}, 1.5);
  EXPECT_GT(probe_a->y() - ay, 0.3) << "a (heading 0) linear.y must move +y";
  EXPECT_LT(std::abs(probe_a->x() - ax), 0.1);
  EXPECT_LT(probe_b->x() - bx, -0.3) << "b (heading 90) linear.y must move -x";
  EXPECT_LT(std::abs(probe_b->y() - by), 0.1);
  fly({probe_a.get(), probe_b.get()}, {twist(0, 0), twist(0, 0)}, 2.0);
}

TEST(Fleet, OneLandingDoesNotDisturbTheOther) {
  const double bx = probe_b->x(), by = probe_b->y();
  probe_a->land();
  ASSERT_TRUE(waitFor([&] { return probe_a->nav().state == kLanded; }, 6.0));
  EXPECT_EQ(probe_b->nav().state, kHovering);
  EXPECT_NEAR(probe_b->z(), 0.8, 0.1);
  EXPECT_LT(std::hypot(probe_b->x() - bx, probe_b->y() - by), 0.1);
  probe_b->land();
  ASSERT_TRUE(waitFor([&] { return probe_b->nav().state == kLanded; }, 6.0));
  EXPECT_EQ(probe_a->status().at_rejected, 0u);
  EXPECT_EQ(probe_b->status().at_rejected, 0u);
}

// ---------------------------------------------------------------- the emulator's own watchdog
TEST(Watchdog, KillingTheDriverHoldsHover) {
  probe_a = std::make_unique<Probe>("a");
  takeoffAndHover(*probe_a);
  fly({probe_a.get()}, {twist(0.6, 0)}, 1.0);
  ASSERT_GT(probe_a->horizontalSpeed(), 0.4);
  const double z_before = probe_a->z();
  // Unload the driver nodelet from its manager: its destructor stops the I/O thread, no more commands.
  ros::NodeHandle nh;
  nodelet::NodeletUnload srv;
  srv.request.name = "/a/ardrone_driver";
  ASSERT_TRUE(ros::service::call("/a/manager/unload_nodelet", srv) && srv.response.success);
  ASSERT_TRUE(waitFor([&] { return probe_a->status().watchdog_hold; }, 1.5)) << "emulator watchdog not triggered";
  EXPECT_NE(probe_a->status().drone_state & (1u << 30), 0u) << "com watchdog bit";
  ros::WallDuration(3.0).sleep();
  const auto st = probe_a->status();
  EXPECT_EQ(st.control_state, kHovering) << "must hover, not land or cut motors";
  EXPECT_LT(probe_a->horizontalSpeed(), 0.2);
  EXPECT_NEAR(probe_a->z(), z_before, 0.1);
  EXPECT_EQ(st.drone_state & kEmergencyBit, 0u);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "ardrone_integration_test");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  probe_a.reset();
  probe_b.reset();
  spinner.stop();
  return rc;
}
