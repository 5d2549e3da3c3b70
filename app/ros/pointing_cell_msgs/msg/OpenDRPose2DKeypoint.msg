# OpenDR's 2-D pose keypoint (opendr_bridge), its layout kept
string kpt_name
int32 x
int32 y
