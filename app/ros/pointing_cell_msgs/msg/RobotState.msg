# ours: what the gripper holds, as the robot knows it (latched on robot_state)
Header header
string holding        # the object instance id, "" for nothing
string holding_class  # its class id, "" for nothing
