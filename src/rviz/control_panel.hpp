// "pf_tracker control": the operator's panel in rviz. Finds the running fleet (every
// /<drone>/controller/state on the master), shows each drone's mode, battery, link and nearest
// clearance live, and sends Takeoff / Track / Hover / Land / Emergency-Reset per drone or to all.
// Buttons a drone's mode machine would refuse are disabled (rules from mission_modes.hpp).
// Ctrl+H sends Hover to all drones. Every ROS call that can block runs on a background thread.
#pragma once

#ifndef Q_MOC_RUN
#include "background_worker.hpp"

#include "pf_tracker/core/control/mission_modes.hpp"

#include <pf_tracker/ControllerState.h>
#include <ros/ros.h>
#include <rviz/panel.h>
#endif

#include <QString>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

class QGridLayout;
class QLabel;
class QPushButton;
class QTimer;

namespace pf_tracker {

class ControlPanel : public rviz::Panel {
  Q_OBJECT

 public:
  explicit ControlPanel(QWidget* parent = nullptr);
  ~ControlPanel() override;
  void onInitialize() override;

 private Q_SLOTS:
  void refresh();
  void hoverAll();

 private:
  struct Row {
    std::size_t colour_index = 0;
    QLabel* name = nullptr;
    QLabel* mode = nullptr;
    QLabel* battery = nullptr;
    QLabel* link = nullptr;
    QLabel* clearance = nullptr;
    QLabel* model = nullptr;  ///< the horizontal model in use and the identifier's confidence (issue 12)
    QWidget* button_line = nullptr;
    std::map<ModeRequest, QPushButton*> buttons;  ///< Emergency and Reset share one button
    ros::Subscriber sub;
    std::optional<ControllerState> state;
    ros::WallTime received;
  };

  void setFleet(const std::vector<std::string>& names);
  void buildRow(const std::string& name, Row& row, int grid_row);
  void updateRow(const std::string& name, Row& row);
  void updateAllRow();
  void send(const std::string& drone, ModeRequest request);  ///< drone "" = all
  void showResult(const QString& text, bool ok);
  void publishLayout();
  QPushButton* makeButton(const QString& text, const QString& object_name);

  ros::NodeHandle nh_;
  ros::Publisher layout_pub_;
  std::string state_suffix_ = "controller/state";
  std::map<std::string, Row> rows_;
  std::map<ModeRequest, QPushButton*> all_buttons_;
  QGridLayout* grid_ = nullptr;
  QLabel* status_ = nullptr;
  QLabel* fleet_label_ = nullptr;
  QTimer* refresh_timer_ = nullptr;
  QString last_layout_;
  int ticks_ = 0;
  bool discovering_ = false;
  unsigned calls_in_flight_ = 0;
  // Destroyed first (declared last): joins the threads before the widgets they report to go away.
  std::unique_ptr<BackgroundWorker> discovery_;
  std::unique_ptr<BackgroundWorker> caller_;
};

}  // namespace pf_tracker
