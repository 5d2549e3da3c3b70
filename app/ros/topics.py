"""The cell's own topic names, shared by its nodes (the reference's names where it has them)."""

POINTERS = {"left": "/gesture_pointer/left_pointer", "right": "/gesture_pointer/right_pointer"}
PEOPLE = "/gesture_pointer/people"  # every tracked person's points, the operator marked
READY = "/cell/ready"  # latched by each node that listens to the cell (snap, decision) once it is up
QUESTIONS = "/cell/question"  # the decision node's questions, JSON: text, kind, options (answer -> id)
