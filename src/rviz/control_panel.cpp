#include "control_panel.hpp"

#include "pf_tracker/core/viz/viz_geometry.hpp"
#include "pf_tracker/core/viz/viz_mode_buttons.hpp"

#include <OGRE/OgreCamera.h>
#include <pf_tracker/SetMode.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/master.h>
#include <rviz/render_panel.h>
#include <rviz/view_controller.h>
#include <rviz/view_manager.h>
#include <rviz/visualization_manager.h>
#include <std_msgs/String.h>

#include <QGridLayout>
#include <QHBoxLayout>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QPushButton>
#include <QShortcut>
#include <QTimer>
#include <QVBoxLayout>

#include <cmath>

namespace pf_tracker {
namespace {

constexpr int kRefreshPeriod_ms = 200;
constexpr int kDiscoveryEveryTicks = 10;  // 2 s
/// A controller publishes its state at least at 2 Hz; silence longer than this means it is gone.
constexpr double kStateSilence_s = 2.0;
const char* const kHoverAllShortcut = "Ctrl+H";

/// Button order in a row; the fifth button is Emergency or, in EMERGENCY, Reset.
constexpr ModeRequest kRowButtons[] = {ModeRequest::Takeoff, ModeRequest::Track, ModeRequest::Hover,
                                       ModeRequest::Land, ModeRequest::Emergency};

QString buttonText(ModeRequest r) {
  switch (r) {
    case ModeRequest::Takeoff:
      return "Takeoff";
    case ModeRequest::Track:
      return "Track";
    case ModeRequest::Hover:
      return "Hover";
    case ModeRequest::Land:
      return "Land";
    case ModeRequest::Emergency:
      return "Emergency";
    case ModeRequest::Reset:
      return "Reset";
  }
  return "?";
}

QString buttonObjectName(ModeRequest r, const std::string& drone) {
  // e.g. "pf_takeoff_drone1", "pf_hover_all"; '/' of nested namespaces becomes '_'
  QString who = drone.empty() ? QString("all") : QString::fromStdString(drone).replace('/', '_');
  return "pf_" + QString(toString(r)).toLower() + "_" + who;
}

QString colourCss(std::size_t index) {
  const viz::Rgba c = viz::droneColour(index);
  return QString("QLabel { color: white; font-weight: bold; padding: 2px 6px; background-color: rgb(%1,%2,%3); }")
      .arg(static_cast<int>(c.r * 255))
      .arg(static_cast<int>(c.g * 255))
      .arg(static_cast<int>(c.b * 255));
}

QJsonArray rectOf(const QWidget* w) {
  const QPoint p = w->mapToGlobal(QPoint(0, 0));
  return QJsonArray{p.x(), p.y(), w->width(), w->height()};
}

}  // namespace

ControlPanel::ControlPanel(QWidget* parent) : rviz::Panel(parent), nh_("~") {
  auto* top = new QVBoxLayout(this);
  fleet_label_ = new QLabel("searching for drones (*/controller/state) ...");
  top->addWidget(fleet_label_);
  grid_ = new QGridLayout();
  const QStringList headers = {"drone", "mode", "battery", "link", "clearance", "model"};
  for (int c = 0; c < headers.size(); ++c) {
    auto* h = new QLabel("<b>" + headers[c] + "</b>");
    grid_->addWidget(h, 0, c);
  }
  top->addLayout(grid_);

  auto* all = new QHBoxLayout();
  all->addWidget(new QLabel("<b>all:</b>"));
  for (ModeRequest r : viz::kPanelRequests) {
    QPushButton* b = makeButton(buttonText(r), buttonObjectName(r, ""));
    all_buttons_[r] = b;
    all->addWidget(b);
    connect(b, &QPushButton::clicked, this, [this, r] { send("", r); });
  }
  top->addLayout(all);
  status_ = new QLabel("Ctrl+H: hover all");
  status_->setObjectName("pf_status");
  status_->setWordWrap(true);
  top->addWidget(status_);
  top->addStretch(1);

  auto* shortcut = new QShortcut(QKeySequence(kHoverAllShortcut), this);
  shortcut->setContext(Qt::ApplicationShortcut);
  connect(shortcut, &QShortcut::activated, this, &ControlPanel::hoverAll);

  discovery_ = std::make_unique<BackgroundWorker>();
  caller_ = std::make_unique<BackgroundWorker>();
  refresh_timer_ = new QTimer(this);
  connect(refresh_timer_, &QTimer::timeout, this, &ControlPanel::refresh);
}

ControlPanel::~ControlPanel() {
  refresh_timer_->stop();
  caller_.reset();  // joins: no job outlives the panel
  discovery_.reset();
}

void ControlPanel::onInitialize() {
  layout_pub_ = nh_.advertise<std_msgs::String>("pf_tracker_control/layout", 1, true);
  refresh_timer_->start(kRefreshPeriod_ms);
  ticks_ = kDiscoveryEveryTicks;  // discover at once
}

QPushButton* ControlPanel::makeButton(const QString& text, const QString& object_name) {
  auto* b = new QPushButton(text);
  b->setObjectName(object_name);
  b->setAccessibleName(object_name);
  b->setFocusPolicy(Qt::NoFocus);  // keep keyboard focus (and Ctrl+H) on the 3D view
  if (text == "Emergency") {
    b->setStyleSheet("QPushButton:enabled { background-color: #c0392b; color: white; font-weight: bold; }");
  }
  return b;
}

void ControlPanel::refresh() {
  if (++ticks_ >= kDiscoveryEveryTicks && !discovering_) {
    ticks_ = 0;
    discovering_ = true;
    const std::string suffix = state_suffix_;
    discovery_->post([this, suffix] {
      ros::master::V_TopicInfo topics;
      const bool ok = ros::master::getTopics(topics);
      std::vector<std::string> names;
      for (const auto& t : topics) {
        names.push_back(t.name);
      }
      const auto drones = viz::dronesFromTopics(names, suffix);
      QMetaObject::invokeMethod(
          this,
          [this, ok, drones] {
            discovering_ = false;
            if (ok) {
              setFleet(drones);
            } else {
              fleet_label_->setText("cannot reach the ROS master");
            }
          },
          Qt::QueuedConnection);
    });
  }
  for (auto& [name, row] : rows_) {
    updateRow(name, row);
  }
  updateAllRow();
  publishLayout();
}

void ControlPanel::setFleet(const std::vector<std::string>& names) {
  std::vector<std::string> current;
  for (const auto& [name, row] : rows_) {
    current.push_back(name);
  }
  if (current == names) {
    return;  // names are sorted on both sides
  }
  for (auto& [name, row] : rows_) {
    for (QWidget* w : {static_cast<QWidget*>(row.name), static_cast<QWidget*>(row.mode),
                       static_cast<QWidget*>(row.battery), static_cast<QWidget*>(row.link),
                       static_cast<QWidget*>(row.clearance)}) {
      delete w;
    }
    delete row.button_line;  // and its buttons
  }
  rows_.clear();
  int grid_row = 1;
  for (std::size_t i = 0; i < names.size(); ++i) {
    Row& row = rows_[names[i]];
    row.colour_index = i;  // sorted order, the same colours as the VisualizationNodelet's markers
    buildRow(names[i], row, grid_row);
    grid_row += 2;
  }
  fleet_label_->setText(names.empty() ? QString("no drones found (*/%1)").arg(QString::fromStdString(state_suffix_))
                                      : QString("%1 drone(s)").arg(names.size()));
}

void ControlPanel::buildRow(const std::string& name, Row& row, int grid_row) {
  const QString qname = QString::fromStdString(name);
  row.name = new QLabel(qname);
  row.name->setStyleSheet(colourCss(row.colour_index));
  row.mode = new QLabel("-");
  row.battery = new QLabel("-");
  row.link = new QLabel("-");
  row.clearance = new QLabel("-");
  row.model = new QLabel("-");
  row.model->setObjectName("pf_model_" + qname);
  row.mode->setObjectName("pf_mode_" + qname);
  grid_->addWidget(row.name, grid_row, 0);
  grid_->addWidget(row.mode, grid_row, 1);
  grid_->addWidget(row.battery, grid_row, 2);
  grid_->addWidget(row.link, grid_row, 3);
  grid_->addWidget(row.clearance, grid_row, 4);
  grid_->addWidget(row.model, grid_row, 5);
  // Buttons on the line below the drone's status: the panel stays narrow enough for rviz's side dock.
  auto* buttons = new QWidget();
  auto* line = new QHBoxLayout(buttons);
  line->setContentsMargins(0, 0, 0, 4);
  row.button_line = buttons;
  grid_->addWidget(buttons, grid_row + 1, 0, 1, 6);
  for (ModeRequest r : kRowButtons) {
    QPushButton* b = makeButton(buttonText(r), buttonObjectName(r, name));
    row.buttons[r] = b;
    line->addWidget(b);
    connect(b, &QPushButton::clicked, this, [this, name, r] {
      // The fifth button sends RESET while the drone is in EMERGENCY.
      const auto it = rows_.find(name);
      const bool reset = r == ModeRequest::Emergency && it != rows_.end() && it->second.state &&
                         it->second.state->mode == ControllerState::EMERGENCY;
      send(name, reset ? ModeRequest::Reset : r);
    });
  }
  row.buttons[ModeRequest::Reset] = row.buttons[ModeRequest::Emergency];
  row.sub = nh_.subscribe<ControllerState>("/" + name + "/" + state_suffix_, 1,
                                           [this, name](const ControllerState::ConstPtr& msg) {
                                             // runs on the UI thread (rviz spins the global queue there)
                                             auto it = rows_.find(name);
                                             if (it != rows_.end()) {
                                               it->second.state = *msg;
                                               it->second.received = ros::WallTime::now();
                                             }
                                           });
}

void ControlPanel::updateRow(const std::string& /*name*/, Row& row) {
  const bool silent = !row.state || (ros::WallTime::now() - row.received).toSec() > kStateSilence_s;
  if (!row.state) {
    for (auto& [r, b] : row.buttons) {
      b->setEnabled(false);
      b->setToolTip("no controller state received yet");
    }
    row.link->setText("waiting");
    return;
  }
  const ControllerState& s = *row.state;
  row.mode->setText(QString::fromStdString(s.mode_name) + (s.identifying ? QString(" (identifying)") : QString()));
  row.battery->setText(s.battery_percent < 0 ? QString("?") : QString("%1 %").arg(s.battery_percent, 0, 'f', 0));
  row.link->setText(silent ? QString("SILENT") : QString::fromStdString(s.link_state));
  row.link->setStyleSheet(!silent && s.link_state == "OK" ? "" : "QLabel { color: #c0392b; font-weight: bold; }");
  row.clearance->setText(std::isfinite(s.nearest_clearance_m) ? QString("%1 m").arg(s.nearest_clearance_m, 0, 'f', 2)
                                                              : QString("-"));
  // The model the mapping flies with: identified (with the identifier's confidence) or the constants.
  row.model->setText(QString("%1 c1 %2 c2 %3 L %4%5")
                         .arg(s.model_identified ? "id" : "fixed")
                         .arg(s.model_drag_per_s, 0, 'f', 2)
                         .arg(s.model_thrust_speed_mps, 0, 'f', 1)
                         .arg(s.model_latency_s, 0, 'f', 2)
                         .arg(s.ident_enabled ? QString(" (%1 %)").arg(100.0 * s.ident_confidence, 0, 'f', 0) : QString()));
  row.model->setToolTip(
      QString("identifier %1: c1 %2 /s, c2 %3 m/s, latency %4 s, confidence %5, excitation %6, %7 windows\n"
              "trim bias %8 %9 m/s^2 (world), heading used %10 deg\n"
              "tilt limit: %12 rad flown, %11 rad for the nominal full-tilt acceleration\n"
              "safety braking planned: %13 m/s^2\n"
              "field: lambda1 %14 /s, approach braking %15 m/s^2")
          .arg(!s.ident_enabled ? "off" : s.ident_valid ? "valid" : "no estimate yet")
          .arg(s.ident_drag_per_s, 0, 'f', 3)
          .arg(s.ident_thrust_speed_mps, 0, 'f', 2)
          .arg(s.ident_delay_s, 0, 'f', 2)
          .arg(s.ident_confidence, 0, 'f', 2)
          .arg(s.ident_excitation, 0, 'f', 3)
          .arg(s.ident_updates)
          .arg(s.trim_bias.x, 0, 'f', 3)
          .arg(s.trim_bias.y, 0, 'f', 3)
          .arg(s.predicted_yaw_rad * 180.0 / M_PI, 0, 'f', 1)
          .arg(s.recommended_euler_angle_max, 0, 'f', 2)
          .arg(s.euler_angle_max, 0, 'f', 2)
          .arg(s.safety_horizontal_decel_mps2, 0, 'f', 2)
          .arg(s.field_lambda1_per_s, 0, 'f', 2)
          .arg(s.field_approach_accel_mps2, 0, 'f', 2));
  std::string tip = s.hold_reason.empty() ? "" : "own hover: " + s.hold_reason;
  if (!s.last_refusal.empty()) {
    tip += (tip.empty() ? "" : "\n") + std::string("last refusal: ") + s.last_refusal;
  }
  row.mode->setToolTip(QString::fromStdString(tip));
  // A drone held in its own hover (stale state, no target) is marked so the operator sees it at once.
  row.mode->setStyleSheet(s.hold_reason.empty() || s.mode != ControllerState::TRACK
                              ? ""
                              : "QLabel { color: #d35400; font-weight: bold; }");

  viz::DroneStatus status;
  status.mode = static_cast<MissionMode>(s.mode);
  status.own_state_ok = s.own_state_ok;
  status.target_ok = s.target_ok;
  status.battery_percent = s.battery_percent;
  status.link_ok = s.link_state == "OK";
  const bool emergency = s.mode == ControllerState::EMERGENCY;
  for (ModeRequest r : kRowButtons) {
    const ModeRequest effective = (r == ModeRequest::Emergency && emergency) ? ModeRequest::Reset : r;
    const viz::ButtonState verdict = s.mode <= ControllerState::EMERGENCY ? viz::panelButton(status, effective)
                                                                          : viz::ButtonState{true, ""};
    QPushButton* b = row.buttons[r];
    b->setText(buttonText(effective));
    // A silent controller keeps Emergency available: the call itself will tell whether it arrives.
    b->setEnabled(verdict.enabled || (silent && effective == ModeRequest::Emergency));
    b->setToolTip(QString::fromStdString(verdict.reason));
  }
}

void ControlPanel::updateAllRow() {
  for (auto& [r, b] : all_buttons_) {
    bool any = false;
    for (auto& [name, row] : rows_) {
      const auto it = row.buttons.find(r);
      const bool emergency = row.state && row.state->mode == ControllerState::EMERGENCY;
      // The shared fifth button shows what it would send: count it only for that request.
      const bool shows_r = (r == ModeRequest::Reset) == emergency || (r != ModeRequest::Emergency && r != ModeRequest::Reset);
      any = any || (it != row.buttons.end() && it->second->isEnabled() && shows_r);
    }
    b->setEnabled(any);
  }
}

void ControlPanel::hoverAll() { send("", ModeRequest::Hover); }

void ControlPanel::send(const std::string& drone, ModeRequest request) {
  std::vector<std::string> fleet;
  for (const auto& [name, row] : rows_) {
    fleet.push_back(name);
  }
  const std::string mode = toString(request);
  ++calls_in_flight_;
  showResult(QString("%1 %2 ...").arg(drone.empty() ? QString("all") : QString::fromStdString(drone)).arg(mode.c_str()),
             true);
  caller_->post([this, drone, mode, fleet] {
    std::vector<std::string> targets = drone.empty() ? std::vector<std::string>{} : std::vector<std::string>{drone};
    std::string text;
    bool ok = true;
    const auto call = [&](const std::string& service, const std::string& who) {
      SetMode srv;
      srv.request.mode = mode;
      if (!ros::service::call(service, srv)) {
        ok = false;
        text += who + ": " + service + " not available; ";
      } else if (!srv.response.success) {
        ok = false;
        text += who + ": " + srv.response.message + "; ";
      } else {
        text += who + ": " + mode + " ok" + (srv.response.message.empty() ? "" : " (" + srv.response.message + ")") + "; ";
      }
    };
    if (drone.empty() && ros::service::exists("/fleet/set_mode", false)) {
      call("/fleet/set_mode", "all");
    } else {
      for (const auto& d : drone.empty() ? fleet : targets) {
        call("/" + d + "/controller/set_mode", d);
      }
      if (drone.empty() && fleet.empty()) {
        ok = false;
        text = "no drones to command";
      }
    }
    if (text.size() >= 2) {
      text.resize(text.size() - 2);  // trailing "; "
    }
    const QString qtext = QString::fromStdString(text);
    QMetaObject::invokeMethod(
        this,
        [this, qtext, ok] {
          --calls_in_flight_;
          showResult(qtext, ok);
        },
        Qt::QueuedConnection);
  });
}

void ControlPanel::showResult(const QString& text, bool ok) {
  status_->setText(text);
  status_->setStyleSheet(ok ? "" : "QLabel { color: #c0392b; font-weight: bold; }");
}

// Test and tooling hook: where every button is on the screen and how the 3D view projects, so an
// offscreen test can click buttons and find markers in a screenshot. Latched; sent when changed.
void ControlPanel::publishLayout() {
  QJsonObject root;
  QJsonObject buttons;
  const auto addButton = [&](const QPushButton* b) {
    QJsonArray r = rectOf(b);
    r.append(b->isEnabled() && b->isVisible());
    r.append(b->text());
    buttons[b->objectName()] = r;
  };
  for (const auto& [r, b] : all_buttons_) {
    addButton(b);
  }
  QJsonObject drones;
  for (const auto& [name, row] : rows_) {
    for (const auto& [r, b] : row.buttons) {
      if (r != ModeRequest::Reset) {
        addButton(b);
      }
    }
    drones[QString::fromStdString(name)] = QJsonArray{row.mode->text(), row.battery->text(), row.link->text(),
                                                      row.clearance->text(), static_cast<int>(row.colour_index),
                                                      rectOf(row.name)};
  }
  root["buttons"] = buttons;
  root["drones"] = drones;
  root["status"] = status_->text();
  root["panel"] = rectOf(this);
  root["calls_in_flight"] = static_cast<int>(calls_in_flight_);
  if (vis_manager_ != nullptr && vis_manager_->getRenderPanel() != nullptr) {
    root["render_panel"] = rectOf(vis_manager_->getRenderPanel());
    rviz::ViewController* view = vis_manager_->getViewManager()->getCurrent();
    if (view != nullptr && view->getCamera() != nullptr) {
      const Ogre::Matrix4 m = view->getCamera()->getProjectionMatrix() * view->getCamera()->getViewMatrix();
      QJsonArray rows;
      for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
          rows.append(static_cast<double>(m[i][j]));
        }
      }
      root["view_projection"] = rows;  // row-major; clip = M * (x, y, z, 1) in the fixed frame
    }
  }
  const QString json = QString::fromUtf8(QJsonDocument(root).toJson(QJsonDocument::Compact));
  if (json != last_layout_) {
    last_layout_ = json;
    std_msgs::String msg;
    msg.data = json.toStdString();
    layout_pub_.publish(msg);
  }
}

}  // namespace pf_tracker

PLUGINLIB_EXPORT_CLASS(pf_tracker::ControlPanel, rviz::Panel)
