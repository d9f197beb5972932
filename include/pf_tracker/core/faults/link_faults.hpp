// Link faults on purpose: what a Wi-Fi link does to AR.Drone datagrams (loss, delay, jitter,
// duplication, reordering, corruption, blackouts), seeded and scheduled, so that a run is replayable.
// Pure logic, no sockets and no ROS: LinkFaultProxy (link_fault_proxy.hpp) puts it on the wire.
#pragma once

#include <cstddef>
#include <cstdint>
#include <queue>
#include <random>
#include <string>
#include <vector>

namespace pf_tracker {
namespace faults {

/// What happens to the datagrams of one channel while it is in force. All rates are per datagram.
struct LinkImpairment {
  double loss_rate = 0.0;        ///< probability a datagram is dropped [0, 1]
  double delay_s = 0.0;          ///< constant extra delay [s], >= 0
  double jitter_s = 0.0;         ///< extra delay uniform in [0, jitter_s] [s], >= 0 (reorders when > the gap)
  double duplicate_rate = 0.0;   ///< probability a datagram is delivered twice [0, 1]
  double reorder_rate = 0.0;     ///< probability a datagram is held back by reorder_hold_s [0, 1]
  double reorder_hold_s = 0.05;  ///< how long a reordered datagram is held [s], > 0
  double corrupt_rate = 0.0;     ///< probability one byte of the datagram is flipped [0, 1]
  bool blackout = false;         ///< drop every datagram
  /// Throws std::invalid_argument("<where>.<field> ...") naming the bad field and value.
  void validate(const std::string& where) const;
  bool none() const;
};

/// One impairment in force during [start_s, end_s) of the schedule's clock.
struct LinkFaultPhase {
  double start_s = 0.0;
  double end_s = 0.0;
  LinkImpairment impairment;
};

/// The faults of one channel: a baseline, phases that replace it during their window (the last
/// phase that covers a time wins), and the seed of every random draw.
struct LinkFaultSchedule {
  LinkImpairment baseline;
  std::vector<LinkFaultPhase> phases;
  std::uint32_t seed = 1;
  void validate(const std::string& where) const;
};

/// Parses a channel's schedule from YAML:
///   {seed: 3, loss_rate: 0.1, jitter_s: 0.02, phases: [{start_s: 5, end_s: 6, blackout: true}]}
/// (baseline keys at the top level). Unknown keys and bad values throw std::invalid_argument
/// naming `where` and the key.
LinkFaultSchedule parseLinkFaultSchedule(const std::string& yaml_text, const std::string& where);

/// Counters of one channel.
struct LinkFaultCounters {
  std::uint64_t received = 0, delivered = 0, dropped = 0, blacked_out = 0, duplicated = 0,
                reordered = 0, corrupted = 0;
};

/// Decides the fate of each datagram (deterministic for a seed and an arrival sequence) and holds
/// the delayed ones until they are due.
class LinkFaultModel {
 public:
  explicit LinkFaultModel(LinkFaultSchedule schedule);

  /// The impairment in force at t_s (seconds on the schedule's clock).
  const LinkImpairment& activeAt(double t_s) const;

  /// A datagram arrived at t_s: queues its deliveries (none if lost, two if duplicated).
  void onDatagram(double t_s, const std::uint8_t* data, std::size_t size);

  /// Moves every delivery due at or before t_s into `out` (in delivery order); returns how many.
  std::size_t popDue(double t_s, std::vector<std::vector<std::uint8_t>>& out);

  /// When the next delivery is due, or a negative value when nothing is queued.
  double nextDueS() const;

  const LinkFaultCounters& counters() const { return counters_; }

 private:
  struct Delivery {
    double due_s;
    std::uint64_t order;  // FIFO among equal due times
    std::vector<std::uint8_t> bytes;
    bool operator>(const Delivery& o) const { return due_s != o.due_s ? due_s > o.due_s : order > o.order; }
  };
  void enqueue(double due_s, std::vector<std::uint8_t> bytes);

  LinkFaultSchedule schedule_;
  std::mt19937 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::priority_queue<Delivery, std::vector<Delivery>, std::greater<Delivery>> queue_;
  std::uint64_t next_order_ = 0;
  LinkFaultCounters counters_;
};

}  // namespace faults
}  // namespace pf_tracker
