// Test node of mocap_sim_pipeline.test: records tf, odom, truth and mocap/bodies while target_sim moves
// the bodies and mocap_sim occludes `hidden` for 1 s, then checks the pipeline (one gtest per claim).
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pf_tracker/BodyArray.h"

namespace {

struct Odom {
  double stamp, receipt;
  double vx, vy;
  std::string frame, child;
};
struct Truth {
  double stamp, vx, vy;
};

struct Recorder {
  std::vector<double> circler_tf;               // stamps of circler's tf samples
  std::vector<std::pair<double, double>> hidden_tf;  // (stamp, receipt)
  std::vector<Odom> circler_odom, posed_odom;
  std::vector<double> hidden_odom;              // receipts
  std::vector<Truth> truth;
  std::vector<std::pair<double, bool>> hidden_stale;  // (receipt, stale) from mocap/bodies
  pf_tracker::BodyArray last_array;
  double t0 = 0.0;
};
Recorder g;

template <class M>
ros::Subscriber subscribe(ros::NodeHandle& nh, const std::string& topic, std::uint32_t queue,
                          const boost::function<void(const boost::shared_ptr<const M>&)>& f) {
  return nh.subscribe<M>(topic, queue, f);
}

Odom toOdom(const nav_msgs::Odometry& m) {
  return {m.header.stamp.toSec(), ros::Time::now().toSec(), m.twist.twist.linear.x, m.twist.twist.linear.y,
          m.header.frame_id, m.child_frame_id};
}

// Gap in hidden's tf of more than 0.1 s: (last stamp before it, receipt of the first sample after it).
bool occlusion(double* last_stamp, double* return_receipt) {
  for (std::size_t i = 1; i < g.hidden_tf.size(); ++i) {
    if (g.hidden_tf[i].first - g.hidden_tf[i - 1].first > 0.1) {
      *last_stamp = g.hidden_tf[i - 1].first;
      *return_receipt = g.hidden_tf[i].second;
      return true;
    }
  }
  return false;
}

TEST(MocapPipeline, OdomRateEqualsMocapRate) {
  ASSERT_GT(g.circler_odom.size(), 500u);
  // Every tf sample in a window gives exactly one odom with the same stamp (processed once, not polled).
  const double a = g.circler_odom.front().stamp + 1.0, b = g.circler_odom.back().stamp - 0.5;
  const auto in = [&](double s) { return s >= a && s <= b; };
  const long n_tf = std::count_if(g.circler_tf.begin(), g.circler_tf.end(), in);
  const long n_odom = std::count_if(g.circler_odom.begin(), g.circler_odom.end(), [&](const Odom& o) { return in(o.stamp); });
  EXPECT_NEAR(n_odom, n_tf, 1) << "odom samples vs mocap samples in the same window";
  const double mocap_rate = ros::NodeHandle("~").param("mocap_rate", 120.0);
  EXPECT_NEAR((n_odom - 1) / (b - a), mocap_rate, 0.1 * mocap_rate) << "odom rate [Hz]";
  std::vector<double> odom_stamps;
  for (const auto& o : g.circler_odom) odom_stamps.push_back(o.stamp);
  for (double s : g.circler_tf) {
    if (in(s)) {
      EXPECT_TRUE(std::binary_search(odom_stamps.begin(), odom_stamps.end(), s)) << "no odom at stamp " << s;
    }
  }
}

TEST(MocapPipeline, OdomFramesSayWorld) {
  ASSERT_FALSE(g.circler_odom.empty());
  EXPECT_EQ(g.circler_odom.back().frame, "world");
  EXPECT_EQ(g.circler_odom.back().child, "world") << "twist is in the world frame";
}

TEST(MocapPipeline, OccludedBodyIsFlaggedStaleWithin200msAndRecovers) {
  double last_stamp = 0.0, back = 0.0;
  ASSERT_TRUE(occlusion(&last_stamp, &back)) << "mocap_sim never occluded 'hidden'";
  double stale_at = -1.0, fresh_at = -1.0;
  for (const auto& [t, stale] : g.hidden_stale) {
    if (stale_at < 0.0 && stale && t > last_stamp) stale_at = t;
    if (stale_at > 0.0 && fresh_at < 0.0 && !stale && t > back) fresh_at = t;
  }
  ASSERT_GT(stale_at, 0.0) << "never flagged stale";
  EXPECT_LE(stale_at - last_stamp, 0.2) << "stale flag delay after the last sample [s]";
  EXPECT_GE(stale_at - last_stamp, 0.15 - 0.01) << "flagged before stale_after";
  ASSERT_GT(fresh_at, 0.0) << "never recovered";
  EXPECT_LE(fresh_at - back, 0.2) << "recovery delay after samples return [s]";
  // No odom while stale, and odom again after recovery.
  const long during = std::count_if(g.hidden_odom.begin(), g.hidden_odom.end(),
                                    [&](double r) { return r > stale_at && r < back; });
  EXPECT_EQ(during, 0) << "odom published while stale";
  EXPECT_TRUE(std::any_of(g.hidden_odom.begin(), g.hidden_odom.end(), [&](double r) { return r > fresh_at; }));
}

TEST(MocapPipeline, MovingTargetVelocityMatchesTruth) {
  ASSERT_GT(g.truth.size(), 100u);
  double sum = 0.0;
  int n = 0;
  for (const auto& o : g.circler_odom) {
    if (o.stamp < g.circler_odom.front().stamp + 1.0) continue;
    auto it = std::lower_bound(g.truth.begin(), g.truth.end(), o.stamp,
                               [](const Truth& t, double s) { return t.stamp < s; });
    if (it == g.truth.begin() || it == g.truth.end()) continue;
    const Truth& p = *(it - 1);
    const Truth& q = *it;
    const double u = (o.stamp - p.stamp) / (q.stamp - p.stamp);
    const double vx = p.vx + u * (q.vx - p.vx), vy = p.vy + u * (q.vy - p.vy);
    sum += std::pow(o.vx - vx, 2) + std::pow(o.vy - vy, 2);
    ++n;
  }
  ASSERT_GT(n, 500);
  const double rms = std::sqrt(sum / n);
  std::printf("circler: %d odom samples, velocity RMS error vs truth %.1f mm/s\n", n, rms * 1e3);
  EXPECT_LE(rms, 0.05) << "velocity RMS error [m/s]";
}

TEST(MocapPipeline, PoseStampedInputIsFiltered) {
  ASSERT_GT(g.posed_odom.size(), 50u);
  EXPECT_NEAR(g.posed_odom.back().vx, 0.5, 0.05);
  EXPECT_NEAR(g.posed_odom.back().vy, 0.0, 0.05);
}

TEST(MocapPipeline, ArrayDescribesEveryBody) {
  const auto& a = g.last_array;
  ASSERT_EQ(a.bodies.size(), 3u);
  EXPECT_EQ(a.header.frame_id, "world");
  for (const auto& b : a.bodies) {
    EXPECT_FALSE(b.stale) << b.name;
    if (b.name == "hidden") {
      EXPECT_EQ(b.role, pf_tracker::BodyState::ROLE_OBSTACLE);
      EXPECT_EQ(b.shape, "box");
      EXPECT_EQ(b.dimensions.size(), 3u);
    } else {
      EXPECT_EQ(b.role, pf_tracker::BodyState::ROLE_TARGET) << b.name;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "mocap_pipeline_check");
  ros::NodeHandle nh;
  auto tf_sub = subscribe<tf2_msgs::TFMessage>(nh, "/tf", 200, [](const tf2_msgs::TFMessage::ConstPtr& m) {
    for (const auto& t : m->transforms) {
      if (t.child_frame_id == "circler") g.circler_tf.push_back(t.header.stamp.toSec());
      if (t.child_frame_id == "hidden_body") g.hidden_tf.emplace_back(t.header.stamp.toSec(), ros::Time::now().toSec());
    }
  });
  auto c_sub = subscribe<nav_msgs::Odometry>(nh, "/circler/odom", 200,
                                                [](const nav_msgs::Odometry::ConstPtr& m) { g.circler_odom.push_back(toOdom(*m)); });
  auto p_sub = subscribe<nav_msgs::Odometry>(nh, "/posed/odom", 200,
                                                [](const nav_msgs::Odometry::ConstPtr& m) { g.posed_odom.push_back(toOdom(*m)); });
  auto h_sub = subscribe<nav_msgs::Odometry>(nh, "/hidden/odom", 200, [](const nav_msgs::Odometry::ConstPtr&) {
    g.hidden_odom.push_back(ros::Time::now().toSec());
  });
  auto t_sub = subscribe<nav_msgs::Odometry>(nh, "/sim/circler/truth", 400, [](const nav_msgs::Odometry::ConstPtr& m) {
    g.truth.push_back({m->header.stamp.toSec(), m->twist.twist.linear.x, m->twist.twist.linear.y});
  });
  auto a_sub = subscribe<pf_tracker::BodyArray>(nh, "/mocap/bodies", 500, [](const pf_tracker::BodyArray::ConstPtr& m) {
    for (const auto& b : m->bodies) {
      if (b.name == "hidden") g.hidden_stale.emplace_back(ros::Time::now().toSec(), b.stale);
    }
    g.last_array = *m;
  });
  auto pose_pub = nh.advertise<geometry_msgs::PoseStamped>("/posed/pose_in", 10);
  ros::Time::waitForValid();
  g.t0 = ros::Time::now().toSec();
  auto pose_timer = nh.createTimer(ros::Duration(0.01), [&](const ros::TimerEvent&) {
    geometry_msgs::PoseStamped p;
    p.header.stamp = ros::Time::now();
    p.header.frame_id = "world";
    p.pose.position.x = 0.5 * (p.header.stamp.toSec() - g.t0);
    p.pose.orientation.w = 1.0;
    pose_pub.publish(p);
  });
  // Record until `hidden` has been occluded and back for 1.5 s (mocap_sim hides it at 4-5 s), at most 40 s.
  while (ros::ok() && ros::Time::now().toSec() - g.t0 < 40.0) {
    ros::spinOnce();
    double last = 0.0, back = 0.0;
    if (occlusion(&last, &back) && ros::Time::now().toSec() - back > 1.5) break;
    ros::WallDuration(0.001).sleep();
  }
  return RUN_ALL_TESTS();
}
