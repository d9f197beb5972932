// ROS parameters -> FormationConfig (one loader per struct). The fleet YAML's `formations:` list is
// put on the parameter server as it is (scripts/fleet_launch.py); this turns one entry into the core
// config and validates it, naming the bad key ("formations[0].slots[1].bearing_deg must be a number").
#pragma once

#include "pf_tracker/core/fleet/formation.hpp"

#include <xmlrpcpp/XmlRpcValue.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace pf_tracker {
namespace formation_params {

inline double number(XmlRpc::XmlRpcValue& v, const std::string& field) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  throw std::invalid_argument(field + " must be a number");
}

inline std::string text(XmlRpc::XmlRpcValue& v, const std::string& field) {
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) throw std::invalid_argument(field + " must be a string");
  return static_cast<std::string>(v);
}

/// One entry of `formations:` (keys in doc/readme/controller.md, "Formations").
inline FormationConfig load(XmlRpc::XmlRpcValue& f, const std::string& field) {
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  if (f.getType() != XmlRpc::XmlRpcValue::TypeStruct) throw std::invalid_argument(field + " must be a mapping");
  FormationConfig c;
  for (auto& kv : f) {
    const std::string& key = kv.first;
    XmlRpc::XmlRpcValue& v = kv.second;
    const std::string at = field + "." + key;
    if (key == "name") c.name = text(v, at);
    else if (key == "target") c.target = text(v, at);
    else if (key == "frame") c.frame = parseFormationFrame(text(v, at));
    else if (key == "even_spacing") {
      if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) throw std::invalid_argument(at + " must be true/false");
      c.even_spacing = static_cast<bool>(v);
    } else if (key == "radius_m") c.radius_m = number(v, at);
    else if (key == "height_m") c.height_m = number(v, at);
    else if (key == "heading_min_speed_mps") c.heading_min_speed_mps = number(v, at);
    else if (key == "heading_rate_limit_radps") c.heading_rate_limit_radps = number(v, at);
    else if (key == "min_slot_spacing_m") c.min_slot_spacing_m = number(v, at);
    else if (key == "drones") {
      if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) throw std::invalid_argument(at + " must be a list");
      for (int i = 0; i < v.size(); ++i) c.drones.push_back(text(v[i], at + "[" + std::to_string(i) + "]"));
    } else if (key == "slots") {
      if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) throw std::invalid_argument(at + " must be a list");
      for (int i = 0; i < v.size(); ++i) {
        const std::string si = at + "[" + std::to_string(i) + "]";
        if (v[i].getType() != XmlRpc::XmlRpcValue::TypeStruct) throw std::invalid_argument(si + " must be a mapping");
        FormationSlotSpec s;
        for (auto& sk : v[i]) {
          if (sk.first == "bearing_deg") s.bearing_rad = number(sk.second, si + ".bearing_deg") * kDegToRad;
          else if (sk.first == "radius_m") s.radius_m = number(sk.second, si + ".radius_m");
          else if (sk.first == "height_m") s.height_m = number(sk.second, si + ".height_m");
          else throw std::invalid_argument(si + " has unknown key '" + sk.first + "'");
        }
        c.slots.push_back(s);
      }
    } else {
      throw std::invalid_argument(field + " has unknown key '" + key + "'");
    }
  }
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(field + ": " + e.what());
  }
  return c;
}

}  // namespace formation_params
}  // namespace pf_tracker
