# ours: one transcript of the speech node (speech/transcript); plain std_msgs/String on the
# reference's speech_transcript is read too (confidence unknown)
Header header
string text
float32 confidence   # the recogniser's, 0..1; -1: none given (typed text, a simulated operator)
bool stop_word       # the stop detector's word (text is that word), not the recogniser's transcript
