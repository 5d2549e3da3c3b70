# One detected object, in the robot base frame (the reference's filter applies downstream)
string class_id
string instance_id
geometry_msgs/Point p_base
float32 score
