# ours: a question the decision layer asks (cell/question): a display shows it, the
# simulated operator answers it
Header header
string text       # the line as spoken
string kind       # which (two of a class) | class (two classes) | confirm (one candidate)
string[] answers  # what the operator may say ...
string[] ids      # ... and the object or area id each answer picks, in the same order
