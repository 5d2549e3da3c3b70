# ours: one arm of one tracked person pointing at the board
int32 person_id             # the person's track id
string arm                  # right | left
geometry_msgs/Point point   # the gesture point, workplane frame
bool operator               # the operator's (the others are bystanders, never selecting)
