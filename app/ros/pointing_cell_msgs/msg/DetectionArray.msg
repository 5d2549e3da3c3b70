Header header
Detection[] detections
