#include "pf_tracker/core/faults/link_faults.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {
namespace faults {

void LinkImpairment::validate(const std::string& where) const {
  requireInRange(where + ".loss_rate", loss_rate, 0.0, 1.0);
  requireNonNegative(where + ".delay_s", delay_s);
  requireNonNegative(where + ".jitter_s", jitter_s);
  requireInRange(where + ".duplicate_rate", duplicate_rate, 0.0, 1.0);
  requireInRange(where + ".reorder_rate", reorder_rate, 0.0, 1.0);
  requirePositive(where + ".reorder_hold_s", reorder_hold_s);
  requireInRange(where + ".corrupt_rate", corrupt_rate, 0.0, 1.0);
}

bool LinkImpairment::none() const {
  return !blackout && loss_rate == 0.0 && delay_s == 0.0 && jitter_s == 0.0 && duplicate_rate == 0.0 &&
         reorder_rate == 0.0 && corrupt_rate == 0.0;
}

void LinkFaultSchedule::validate(const std::string& where) const {
  baseline.validate(where);
  for (std::size_t i = 0; i < phases.size(); ++i) {
    const std::string name = where + ".phases[" + std::to_string(i) + "]";
    requireNonNegative(name + ".start_s", phases[i].start_s);
    requireFinite(name + ".end_s", phases[i].end_s);
    if (!(phases[i].end_s > phases[i].start_s)) {
      throw std::invalid_argument(name + ": end_s (" + std::to_string(phases[i].end_s) +
                                  ") must be after start_s (" + std::to_string(phases[i].start_s) + ")");
    }
    phases[i].impairment.validate(name);
  }
}

namespace {

const std::set<std::string> kImpairmentKeys = {"loss_rate",    "delay_s",        "jitter_s",
                                               "duplicate_rate", "reorder_rate", "reorder_hold_s",
                                               "corrupt_rate", "blackout"};

double numberAt(const YAML::Node& node, const std::string& field) {
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument(field + " must be a number, got '" + YAML::Dump(node) + "'");
  }
}

void readImpairment(const YAML::Node& node, const std::string& where, const std::set<std::string>& extra,
                    LinkImpairment& out) {
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) throw std::invalid_argument(where + ": keys must be plain names");
    const std::string key = kv.first.as<std::string>();
    if (!kImpairmentKeys.count(key) && !extra.count(key)) {
      throw std::invalid_argument(where + ": unknown key '" + key + "'");
    }
  }
  auto number = [&](const char* key, double& value) {
    if (node[key]) value = numberAt(node[key], where + "." + key);
  };
  number("loss_rate", out.loss_rate);
  number("delay_s", out.delay_s);
  number("jitter_s", out.jitter_s);
  number("duplicate_rate", out.duplicate_rate);
  number("reorder_rate", out.reorder_rate);
  number("reorder_hold_s", out.reorder_hold_s);
  number("corrupt_rate", out.corrupt_rate);
  if (node["blackout"]) {
    try {
      out.blackout = node["blackout"].as<bool>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(where + ".blackout must be true or false");
    }
  }
}

}  // namespace

LinkFaultSchedule parseLinkFaultSchedule(const std::string& yaml_text, const std::string& where) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(where + ": not valid YAML (" + e.what() + ")");
  }
  LinkFaultSchedule schedule;
  if (!root || root.IsNull()) return schedule;
  if (!root.IsMap()) throw std::invalid_argument(where + ": must be a mapping of fault keys");
  readImpairment(root, where, {"seed", "phases"}, schedule.baseline);
  if (root["seed"]) {
    const double seed = numberAt(root["seed"], where + ".seed");
    if (seed < 0 || seed > 4294967295.0 || seed != std::floor(seed)) {
      throw std::invalid_argument(where + ".seed must be an integer in [0, 2^32), got " + std::to_string(seed));
    }
    schedule.seed = static_cast<std::uint32_t>(seed);
  }
  if (root["phases"]) {
    if (!root["phases"].IsSequence()) throw std::invalid_argument(where + ".phases must be a list");
    for (std::size_t i = 0; i < root["phases"].size(); ++i) {
      const YAML::Node p = root["phases"][i];
      const std::string name = where + ".phases[" + std::to_string(i) + "]";
      if (!p.IsMap() || !p["start_s"] || !p["end_s"]) {
        throw std::invalid_argument(name + " must be a mapping with start_s and end_s");
      }
      LinkFaultPhase phase;
      phase.start_s = numberAt(p["start_s"], name + ".start_s");
      phase.end_s = numberAt(p["end_s"], name + ".end_s");
      readImpairment(p, name, {"start_s", "end_s"}, phase.impairment);
      schedule.phases.push_back(phase);
    }
  }
  schedule.validate(where);
  return schedule;
}

LinkFaultModel::LinkFaultModel(LinkFaultSchedule schedule) : schedule_(std::move(schedule)), rng_(schedule_.seed) {
  schedule_.validate("link faults");
}

const LinkImpairment& LinkFaultModel::activeAt(double t_s) const {
  for (auto it = schedule_.phases.rbegin(); it != schedule_.phases.rend(); ++it) {
    if (t_s >= it->start_s && t_s < it->end_s) return it->impairment;
  }
  return schedule_.baseline;
}

void LinkFaultModel::enqueue(double due_s, std::vector<std::uint8_t> bytes) {
  queue_.push(Delivery{due_s, next_order_++, std::move(bytes)});
}

void LinkFaultModel::onDatagram(double t_s, const std::uint8_t* data, std::size_t size) {
  ++counters_.received;
  const LinkImpairment& f = activeAt(t_s);
  // Every draw happens for every datagram, in a fixed order, so that one fault's rate does not
  // shift the random sequence of the others (a schedule replays the same way when one rate changes).
  const double loss_draw = unit_(rng_), dup_draw = unit_(rng_), reorder_draw = unit_(rng_);
  const double corrupt_draw = unit_(rng_), jitter_draw = unit_(rng_), jitter_dup_draw = unit_(rng_);
  const std::size_t corrupt_index = size ? static_cast<std::size_t>(unit_(rng_) * size) % size : 0;
  const std::uint8_t corrupt_mask = static_cast<std::uint8_t>(1u + static_cast<unsigned>(unit_(rng_) * 255.0) % 255u);
  if (f.blackout) {
    ++counters_.blacked_out;
    return;
  }
  if (loss_draw < f.loss_rate) {
    ++counters_.dropped;
    return;
  }
  std::vector<std::uint8_t> bytes(data, data + size);
  if (corrupt_draw < f.corrupt_rate && size > 0) {
    bytes[corrupt_index] ^= corrupt_mask;
    ++counters_.corrupted;
  }
  double due = t_s + f.delay_s + jitter_draw * f.jitter_s;
  if (reorder_draw < f.reorder_rate) {
    due += f.reorder_hold_s;
    ++counters_.reordered;
  }
  if (dup_draw < f.duplicate_rate) {
    ++counters_.duplicated;
    enqueue(t_s + f.delay_s + jitter_dup_draw * f.jitter_s, bytes);
  }
  enqueue(due, std::move(bytes));
}

std::size_t LinkFaultModel::popDue(double t_s, std::vector<std::vector<std::uint8_t>>& out) {
  std::size_t n = 0;
  while (!queue_.empty() && queue_.top().due_s <= t_s) {
    // priority_queue::top is const: the bytes are copied once here (datagrams are < 4 kB).
    out.push_back(queue_.top().bytes);
    queue_.pop();
    ++counters_.delivered;
    ++n;
  }
  return n;
}

double LinkFaultModel::nextDueS() const { return queue_.empty() ? -1.0 : queue_.top().due_s; }

}  // namespace faults
}  // namespace pf_tracker
