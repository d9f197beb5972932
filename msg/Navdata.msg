# AR.Drone 2.0 navdata on ardrone/navdata: exactly the fields of ardrone_autonomy's Navdata.msg (same
# ROS MD5, so nodes typed on ardrone_autonomy/Navdata connect; test/data/ardrone_autonomy/Navdata.msg is
# the reference and test_navdata_msg_md5 checks it). Units and REP-103 signs as ardrone_autonomy.
# Fields that are not ardrone_autonomy's are on ardrone/navdata_extra (pf_tracker/NavdataExtra).
Header header
float32 batteryPercent   # [%]
# ctrl_state >> 16: 0 Unknown, 1 Inited, 2 Landed, 3 and 7 Flying, 4 Hovering, 5 Test, 6 Taking off,
# 8 Landing, 9 Looping
uint32 state
int32 magX
int32 magY
int32 magZ
int32 pressure           # [Pa]
int32 temp               # pressure sensor temperature [0.1 degC]
float32 wind_speed       # [m/s]
float32 wind_angle       # [deg]
float32 wind_comp_angle  # [deg]
float32 rotX             # roll [deg], left side up positive (REP-103)
float32 rotY             # pitch [deg], nose down positive (REP-103)
float32 rotZ             # yaw [deg], counter-clockwise positive (REP-103)
int32 altd               # altitude [mm] (ardrone_autonomy's comment says cm; the firmware sends mm)
float32 vx               # body-frame velocity [mm/s], forward
float32 vy               # [mm/s], left
float32 vz               # [mm/s], up
float32 ax               # [g]
float32 ay               # [g]
float32 az               # [g]
uint8 motor1             # PWM [0..255]
uint8 motor2
uint8 motor3
uint8 motor4
uint32 tags_count
uint32[] tags_type
uint32[] tags_xc
uint32[] tags_yc
uint32[] tags_width
uint32[] tags_height
float32[] tags_orientation
float32[] tags_distance
float32 tm               # drone time [us]
