"""The ROS1 adapters (Debian's ros_comm 1.15): message generation, the one module of message
conversions, and the nodes. Nothing outside ``app/ros`` imports rospy."""
