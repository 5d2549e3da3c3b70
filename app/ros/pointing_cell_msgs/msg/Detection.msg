# One detected object, stamped: its position in the frame its header names (the cell's
# robot.base_frame from our nodes; the reference's filter applies downstream)
Header header
string class_id
string instance_id
geometry_msgs/Point position
float32 score
