# OpenDR's 2-D pose message (opendr_bridge), its layout kept: one message per person
Header header
int32 pose_id
float32 conf
OpenDRPose2DKeypoint[] keypoint_list
