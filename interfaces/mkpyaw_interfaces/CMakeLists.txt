cmake_minimum_required(VERSION 3.8)
project(mkpyaw_interfaces)

# Message types of mkpyaw_ros. The .msg sources live in the repository's top-level msg/ directory
# (two levels up from this package, symbolic links resolved); a copy in ./msg (e.g. on Windows) or
# -DMKPYAW_MSG_ROOT=<dir containing msg/> takes precedence.
# Build with colcon in a ROS 2 workspace, or into a plain venv with scripts/build_interfaces.sh.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

set(_msgs ContactPatch WheelContact WheelsetContact VehicleContact)
if(NOT MKPYAW_MSG_ROOT)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/msg/WheelsetContact.msg")
    set(MKPYAW_MSG_ROOT "${CMAKE_CURRENT_SOURCE_DIR}")
  else()
    get_filename_component(_here "${CMAKE_CURRENT_SOURCE_DIR}" REALPATH)
    get_filename_component(MKPYAW_MSG_ROOT "${_here}/../.." ABSOLUTE)
  endif()
endif()
if(NOT EXISTS "${MKPYAW_MSG_ROOT}/msg/WheelsetContact.msg")
  message(FATAL_ERROR "mkpyaw_interfaces: no msg/WheelsetContact.msg under ${MKPYAW_MSG_ROOT}; "
                      "set -DMKPYAW_MSG_ROOT=<repository root>")
endif()

# Services live in this package's srv/ (they are not shared with the Python package's sources).
set(_srvs ComputeContact RigidContact Reset)

# "<base>:<relative>" tuples: rosidl reads <base>/msg/X.msg and installs it as share/<pkg>/msg/X.msg
set(_files "")
foreach(_m ${_msgs})
  list(APPEND _files "${MKPYAW_MSG_ROOT}:msg/${_m}.msg")
endforeach()
foreach(_s ${_srvs})
  list(APPEND _files "${CMAKE_CURRENT_SOURCE_DIR}:srv/${_s}.srv")
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  ${_files}
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
