# ours: what the decision node heard, parsed once (cell/utterance): the snap node's speech
# strategies read what was named; "" for a field not said
Header header        # stamp: when it was heard
string text
string command       # pick | place | give | stop | repeat
string object_class  # a class id named
string group         # a group id named
string area          # a place area id named
string direction     # left | right | near | far
string answer        # yes | no
