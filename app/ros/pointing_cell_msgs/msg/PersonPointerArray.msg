# ours: every tracked person's gesture points in one frame (/gesture_pointer/people)
Header header
PersonPointer[] pointers
