# Normal wheel-rail contact of a whole vehicle for one input geometry_msgs/PoseArray (one vehicle step;
# published by mkpyaw-node on <namespace>/vehicle/contact, docs/ros.md "Vehicle topics").
# Units SI (REP 103): m, N, Pa, rad, s; frames as in ContactPatch.msg.

# Copied from the input PoseArray (stamp and frame_id unchanged).
std_msgs/Header header

# Wall-clock time the node spent on this vehicle step (decode, every wheelset, encoding), s.
float64 computation_time

# Number of this vehicle result since the node started (counts every PoseArray, including rejected ones).
uint64 sequence

# One entry per wheelset, in the order of the node's parameter wheelsets.ids (= the order of the input
# poses). Each is exactly the WheelsetContact the wheelset's own contact topic carries for that pose: a copy
# of the PoseArray's header, the wheelset's own sequence counter (shared with its wheelset topic), statuses.
WheelsetContact[] wheelsets
