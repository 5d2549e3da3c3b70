# One detector run: every object it saw (an empty list: it saw nothing), in the header's frame
Header header
Detection[] detections
