# ours: the decision tree after a tick that changed what ran (~tree of the decision node, latched)
Header header        # stamp: the tick's time
uint32 tick          # the tree's tick count
string status        # the root's status: SUCCESS | FAILURE | RUNNING | INVALID
string running       # the deepest running behaviour's name ("" when nothing runs)
string text          # py_trees' unicode display of what ran, with statuses
string nodes_json    # the node table, JSON: id, name, kind, memory, parent, status, feedback, ran
