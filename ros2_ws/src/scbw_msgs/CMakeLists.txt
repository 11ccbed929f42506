cmake_minimum_required(VERSION 3.8)
project(scbw_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LegJoints.msg"
  "msg/ContactForce.msg"
  "msg/LegState.msg"
  "msg/BodySample.msg"
  "msg/BodyState.msg"
  "msg/MuscleSet.msg"
  "msg/MuscleSample.msg"
  "msg/MuscleCommand.msg"
  "msg/MuscleState.msg"
  "msg/PulseSet.msg"
  "msg/SpinalSample.msg"
  "msg/SpinalState.msg"
  "msg/VoluntaryPulse.msg"
  "msg/RunStatus.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
