// The control panel's BackgroundWorker: jobs run in order, off the posting thread, and destruction
// joins (dropping jobs not yet started) instead of leaving a thread behind.
#include "../../src/rviz/background_worker.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

using pf_tracker::BackgroundWorker;

TEST(BackgroundWorker, RunsJobsInOrderOffTheCallerThread) {
  std::vector<int> order;
  std::mutex m;
  std::promise<std::thread::id> ran_on;
  std::promise<void> done;
  {
    BackgroundWorker worker;
    worker.post([&] { ran_on.set_value(std::this_thread::get_id()); });
    for (int i = 0; i < 50; ++i) {
      worker.post([&, i] {
        std::lock_guard<std::mutex> l(m);
        order.push_back(i);
      });
    }
    worker.post([&] { done.set_value(); });
    ASSERT_EQ(done.get_future().wait_for(std::chrono::seconds(10)), std::future_status::ready);
  }
  EXPECT_NE(ran_on.get_future().get(), std::this_thread::get_id());
  ASSERT_EQ(order.size(), 50U);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(order[i], i);
  }
}

TEST(BackgroundWorker, PostingNeverWaitsForARunningJob) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> finished{0};
  BackgroundWorker worker;
  worker.post([gate, &finished] {
    gate.wait();  // a "service call" that hangs until released
    ++finished;
  });
  worker.post([&finished] { ++finished; });  // returns at once although the worker is busy
  EXPECT_EQ(finished.load(), 0);
  release.set_value();
  for (int i = 0; i < 1000 && finished.load() < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(finished.load(), 2);
}

TEST(BackgroundWorker, DestructionDropsPendingJobsAndJoins) {
  std::atomic<int> ran{0};
  std::promise<void> started;
  {
    BackgroundWorker worker;
    worker.post([&] {
      started.set_value();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      ++ran;
    });
    for (int i = 0; i < 10; ++i) {
      worker.post([&] { ++ran; });
    }
    started.get_future().wait();
  }  // joins: the running job finishes, the ten queued ones are dropped
  EXPECT_EQ(ran.load(), 1);
}
